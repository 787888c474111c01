"""What a launcher's environment gives a controller (the Rust SDK's `Options::from_env` rules):
every value in its range or refused by name, never a float that cannot be slept on."""

import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
from simbus.bus import Options  # noqa: E402


class FromEnv(unittest.TestCase):
    def test_the_launchers_environment_gives_the_options(self):
        o = Options.from_env({"SIMBUS_RUN_ID": "r-1", "SIMBUS_TAKEOVER": "1", "SIMBUS_PLANT_TIMEOUT_S": "2.5", "SIMBUS_CONTROLLER_TAG": "00ab"})
        self.assertEqual((o.run_id, o.takeover, o.cold, o.plant_timeout_s, o.tag), ("r-1", True, False, 2.5, 0xAB))
        # Spaces around the number are trimmed, as the Rust SDK trims them (shared::args).
        self.assertEqual(Options.from_env({"SIMBUS_RUN_ID": "r", "SIMBUS_PLANT_TIMEOUT_S": " 2.5 "}).plant_timeout_s, 2.5)

    def test_extreme_or_meaningless_durations_and_tags_are_refused_naming_the_variable(self):
        for v in ["-1", "0", "nan", "inf", "1e300", "5e-324", "abc", "1_0", "0x10", "2 .5"]:
            with self.assertRaises(ValueError) as e:
                Options.from_env({"SIMBUS_RUN_ID": "r", "SIMBUS_PLANT_TIMEOUT_S": v})
            self.assertIn("SIMBUS_PLANT_TIMEOUT_S", str(e.exception))
        for v in ["", "0", "xyz", "1" * 17, "-1", "+f", " f", "0x1f", "1_f"]:
            with self.assertRaises(ValueError) as e:
                Options.from_env({"SIMBUS_RUN_ID": "r", "SIMBUS_CONTROLLER_TAG": v})
            self.assertIn("SIMBUS_CONTROLLER_TAG", str(e.exception))
        for v in ["abc", "-1", "4294967307", " 11", "1_1"]:
            with self.assertRaises(ValueError) as e:
                Options.from_env({"SIMBUS_RUN_ID": "r", "SIMBUS_PROTOCOL": v})
            self.assertIn("SIMBUS_PROTOCOL", str(e.exception))


if __name__ == "__main__":
    unittest.main()


class ScheduleText(unittest.TestCase):
    def test_the_runs_schedule_is_read_only_as_the_launcher_checked_it(self):
        import hashlib
        import os
        import tempfile
        from simbus import schedule_text
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "schedule.json")
            with open(path, "w") as f:
                f.write('{"schedule": {}}\n')
            digest = hashlib.sha256(b'{"schedule": {}}\n').hexdigest()
            old = {k: os.environ.get(k) for k in ("SIMBUS_SCHEDULE", "SIMBUS_SCHEDULE_SHA256")}
            try:
                os.environ["SIMBUS_SCHEDULE"], os.environ["SIMBUS_SCHEDULE_SHA256"] = path, digest
                self.assertEqual(schedule_text(), '{"schedule": {}}\n')
                with open(path, "a") as f:
                    f.write(" ")
                with self.assertRaises(ValueError) as e:
                    schedule_text()
                self.assertIn("changed since the run began", str(e.exception))
                self.assertIn(path, str(e.exception))
            finally:
                for k, v in old.items():
                    if v is None:
                        os.environ.pop(k, None)
                    else:
                        os.environ[k] = v

    def test_a_schedule_is_read_from_a_regular_file_of_bounded_size_only(self):
        # Was (the twelfth hostile session): /dev/zero was read until memory ran out, and a
        # FIFO blocked the controller in its open.
        import os
        import tempfile
        from simbus import schedule_text
        for path in ("/dev/zero", "/dev/null"):
            with self.assertRaises(ValueError) as e:
                schedule_text(path)
            self.assertIn("not a regular file", str(e.exception))
        with tempfile.TemporaryDirectory() as d:
            fifo = os.path.join(d, "fifo")
            os.mkfifo(fifo)
            with self.assertRaises(ValueError) as e:
                schedule_text(fifo)
            self.assertIn(fifo, str(e.exception))
            with self.assertRaises(ValueError) as e:
                schedule_text(d)
            self.assertIn("not a regular file", str(e.exception))
