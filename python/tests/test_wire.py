"""The ctypes structures against the layout the Rust side writes
(shared/tests/fixtures/wire_layout.json, checked there against the Rust types): every size,
alignment and field offset, and the two hashes the headers and declarations carry."""

import ctypes
import json
import os
import sys
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, ".."))
from simbus import wire  # noqa: E402
from simbus.controller import FIXED_COLUMNS, check_declaration  # noqa: E402

LAYOUT = os.path.join(HERE, "..", "..", "shared", "tests", "fixtures", "wire_layout.json")


class WireLayout(unittest.TestCase):
    def test_every_structure_has_the_rust_types_size_alignment_and_field_offsets(self):
        with open(LAYOUT) as f:
            doc = json.load(f)
        self.assertEqual(doc["protocol"], wire.PROTOCOL_VERSION)
        by_name = {t.type_name(): t for t in wire.STRUCTS}
        self.assertEqual(set(by_name), set(doc["types"]))
        for name, rust in doc["types"].items():
            t = by_name[name]
            self.assertEqual((ctypes.sizeof(t), ctypes.alignment(t)), (rust["size"], rust["align"]), name)
            for field, offset in rust["fields"].items():
                self.assertEqual(getattr(t, field).offset, offset, f"{name}.{field}")

    def test_every_service_is_sized_as_the_rust_side_makes_it(self):
        with open(LAYOUT) as f:
            doc = json.load(f)
        self.assertEqual(doc["controllers_at_once"], wire.CONTROLLERS_AT_ONCE)
        self.assertEqual(doc["max_schedule_bytes"], wire.MAX_SCHEDULE_BYTES)
        rust = {s["service"]: (s["history"], s["buffer"], s["subscribers"], s["publishers"]) for s in doc["services"]}
        self.assertEqual(rust, wire.SIZINGS)

    def test_every_code_is_the_rust_sides(self):
        with open(LAYOUT) as f:
            codes = json.load(f)["codes"]
        self.assertEqual(codes["PlantState.kind"], {"normal": wire.NORMAL, "last": wire.LAST, "end": wire.END})
        self.assertEqual(codes["PlantState.controller_fault"], {"none": wire.FAULT_NONE, "crash": wire.FAULT_CRASH, "hang": wire.FAULT_HANG})
        self.assertEqual(codes["PlantState.controller_fault_restart"], {str(i): name for i, name in enumerate(wire.RESTARTS)})
        self.assertEqual(codes["ControlCommand.flags"], {"cold_join": wire.COLD_JOIN, "leaving": wire.LEAVING})

    def test_the_trajectorys_fixed_columns_are_the_rust_sides(self):
        with open(LAYOUT) as f:
            doc = json.load(f)
        self.assertEqual(list(FIXED_COLUMNS), doc["trajectory_columns"])

    def test_run_numbers_and_layouts_are_the_rust_sides_fnv1a(self):
        # FNV-1a test vectors (draft-eastlake-fnv): 64-bit "" and "a"; 32-bit "a" is 0xe40c292c.
        self.assertEqual(wire.run_number(""), 0xCBF29CE484222325)
        self.assertEqual(wire.run_number("a"), 0xAF63DC4C8601EC8C)
        # A declaration hashes name, NUL, unit, NUL: ("a", "") hashes the bytes a\0\0.
        h = 0x811C9DC5
        for b in b"a\0\0":
            h = ((h ^ b) * 0x01000193) & 0xFFFFFFFF
        self.assertEqual(wire.layout_of([("a", "")]), h)
        self.assertNotEqual(wire.layout_of([("a", "deg")]), wire.layout_of([("a", "rad")]))

    def test_a_declaration_is_held_to_the_rust_sides_rules(self):
        check_declaration("pitch-hold-py", [("gamma_cmd_deg", "deg")])
        for name, telemetry, words in [
            ("Pitch", [], "controller name"),
            ("p", [("Theta", "")], "telemetry[0]"),
            ("p", [("alpha_deg", "deg")], "already has"),
            ("p", [("events", "")], "already has"),
            ("p", [("a", ""), ("a", "")], "twice"),
            ("p", [("a", "x\ny")], "unit"),
            ("p", [("a", "")] * 65, "at most 64"),
        ]:
            with self.assertRaises(ValueError) as e:
                check_declaration(name, telemetry)
            self.assertIn(words, str(e.exception))


if __name__ == "__main__":
    unittest.main()
