"""The SDK's clean-up takes what iceoryx2 made for a run and nothing of a user's, by the rule
the Rust side follows (shared/tests/fixtures/iceoryx2_names.json, written by
`shared::bus::domain`'s test): the same suffixes, the same names told apart; a user's file and
folder beside a run's survive its release; the bus root is owner-only."""

import json
import os
import socket
import stat
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
from simbus import bus  # noqa: E402

NAMES = os.path.join(HERE, "..", "..", "shared", "tests", "fixtures", "iceoryx2_names.json")


class IceoryxNames(unittest.TestCase):
    def test_the_suffixes_and_the_names_are_the_rust_sides(self):
        with open(NAMES) as f:
            doc = json.load(f)
        self.assertEqual(list(bus.IOX2_SUFFIXES), doc["suffixes"])
        for name in doc["made"]:
            self.assertTrue(bus.made_by_iceoryx2(name, doc["prefix"]), name)
        for name in doc["users"]:
            self.assertFalse(bus.made_by_iceoryx2(name, doc["prefix"]), name)

    def test_a_users_files_beside_a_runs_survive_its_clean_up(self):
        run = f"pytest-names-{os.getpid()}"
        root = bus._bus_root()
        notes = f"{bus.SHM}/sb{run}_notes.txt"
        ours = f"{bus.SHM}/sb{run}_0354a209029e7d094a819e2d4030ea331e6caaf0_158456763618682140202511640745.data"
        mine = f"{root}/{run}/mystuff"
        os.makedirs(f"{root}/{run}/services", exist_ok=True)
        os.makedirs(mine, exist_ok=True)
        event = f"{root}/{run}/sb{run}_316913088628797824819624159401.event"
        s = socket.socket(socket.AF_UNIX)
        s.bind(event)
        s.close()
        for path in (notes, ours, f"{mine}/important.txt", f"{root}/{run}/services/sb{run}_775328b64722b7f65c9f8309970488a6beebdd45.service"):
            with open(path, "w") as f:
                f.write("x")
        try:
            bus._remove_run_resources(run)
            self.assertTrue(os.path.exists(notes) and os.path.exists(f"{mine}/important.txt"))
            self.assertFalse(os.path.exists(ours) or os.path.exists(event) or os.path.exists(f"{root}/{run}/services"))
        finally:
            for path in (notes, f"{mine}/important.txt"):
                if os.path.exists(path):
                    os.remove(path)
            for d in (mine, f"{root}/{run}"):
                if os.path.isdir(d):
                    os.rmdir(d)

    def test_the_bus_root_is_owner_only(self):
        root = bus._bus_root()
        info = os.lstat(root)
        self.assertTrue(stat.S_ISDIR(info.st_mode) and info.st_uid == os.getuid() and info.st_mode & 0o077 == 0, oct(info.st_mode))


if __name__ == "__main__":
    unittest.main()
