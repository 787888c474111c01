#!/usr/bin/env python3
"""The reference data of NASA's atmospheric 6-DOF check cases 1-16, as committed here.

Reads the published outputs of the participating simulations (the data package of
NASA/TM-2015-218675, folder `Atmospheric_checkcases/Atmos_NN_<name>/Atmos_NN_sim_MM.csv`, as
distributed in NASA's simupy-flight, `NESC_data/`) and writes, for each case NN and simulation
MM, `NN/sim_MM.csv` beside this script: the compared columns below (those a simulation did
not publish are left out of its file), on the data's 0.1 s grid (simulation 5 published at
0.01 s, its times in single precision: its rows at the tenths are kept), from 0 to each case's
end (30 s for the cases of the sphere and the brick; the F-16's cases as long as all three of
their simulations flew them: 180 s for the trims and the circles, 20, 20, 30 and 60 s for
13.1-13.4). Case 14 (a supersonic F-16 dive) was not published. The numbers are the published
text, unchanged.

    checkcases/reference/extract.py PATH/TO/Atmospheric_checkcases
"""
import csv
import pathlib
import sys

COLUMNS = [
    "time",
    "altitudeMsl_ft", "latitude_deg", "longitude_deg",
    "gePosition_ft_X", "gePosition_ft_Y", "gePosition_ft_Z",
    "feVelocity_ft_s_X", "feVelocity_ft_s_Y", "feVelocity_ft_s_Z",
    "eulerAngle_deg_Yaw", "eulerAngle_deg_Pitch", "eulerAngle_deg_Roll",
    "bodyAngularRateWrtEi_deg_s_Roll", "bodyAngularRateWrtEi_deg_s_Pitch", "bodyAngularRateWrtEi_deg_s_Yaw",
    "localGravity_ft_s2",
    "airDensity_slug_ft3", "speedOfSound_ft_s", "ambientPressure_lbf_ft2", "ambientTemperature_dgR",
    "mach", "dynamicPressure_lbf_ft2", "trueAirspeed_nmi_h",
]
# Each case's id (NASA's folder names: 13p1 is case 13.1) and how far it is kept, s.
CASES = [(f"{n:02d}", 30.0) for n in range(1, 11)] + [("11", 180.0), ("12", 180.0), ("13p1", 20.0), ("13p2", 20.0), ("13p3", 30.0), ("13p4", 60.0), ("15", 180.0), ("16", 180.0)]


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    source = pathlib.Path(sys.argv[1])
    here = pathlib.Path(__file__).resolve().parent
    written = 0
    for case, end_s in CASES:
        folders = sorted(source.glob(f"Atmos_{case}_*"))
        if len(folders) != 1:
            sys.exit(f"{source}: expected one folder Atmos_{case}_*, found {len(folders)}")
        out = here / case
        out.mkdir(exist_ok=True)
        for data in sorted(folders[0].glob(f"Atmos_{case}_sim_*.csv")):
            sim = data.stem.rsplit("_", 1)[1]
            with open(data, newline="") as f:
                rows = list(csv.reader(f))
            header = [h.strip() for h in rows[0]]
            # A column a file names twice is read from its first.
            at = {}
            for i, name in enumerate(header):
                at.setdefault(name, i)
            kept = [c for c in COLUMNS if c in at]
            if "time" not in at:
                sys.exit(f"{data}: no time column")
            lines = [kept]
            for row in rows[1:]:
                if not row or not row[at["time"]].strip():
                    continue
                t = float(row[at["time"]])
                tenths = round(t * 10)
                # Simulation 5's times are single precision (29.899999618530273 for 29.9).
                if abs(t * 10 - tenths) > 1e-4 or t > end_s + 1e-5:
                    continue
                lines.append([row[at[c]].strip() for c in kept])
            with open(out / f"sim_{sim}.csv", "w", newline="") as f:
                csv.writer(f, lineterminator="\n").writerows(lines)
            written += 1
            print(f"{out.name}/sim_{sim}.csv: {len(lines) - 1} rows, {len(kept)} columns")
    print(f"{written} files")


if __name__ == "__main__":
    main()
