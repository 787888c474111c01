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

    def test_extreme_or_meaningless_durations_and_tags_are_refused_naming_the_variable(self):
        for v in ["-1", "0", "nan", "inf", "1e300", "5e-324", "abc", "1_0", " 2.5", "2.5 ", "0x10"]:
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
