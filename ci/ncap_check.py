#!/usr/bin/env python3
"""Cross-checks the points of `sil ncap --json` with an independent calculator.

For every configuration and layout of the JSON, fills the CCCscp block of the
`euroncap-rating-2026` package's own template (`data/ca_template.xlsx`, sheet
"FC - Car & PTW pred.") with the grid's colours (green: avoided, red: impact) by
openpyxl, reads it back with the package's loader, parses the CCCscp matrix with
the package's `matrix_processing.get_test_matrix_from_region`, as its
`compute_stage_score` does (its cells, its standard and
extended ranges, its excluded cells) and scores it with the package's
`test_info.compute_predicted_score` (standard 6 points, extended 0.75 with its
bands), rounded half up to 3 decimals by the package's `round_half_up`, as its
`compute_score` rounds scenario scores.

The robustness layer (0.75 points) and the verification-test discount are not
part of the comparison: the first is not modelled by the SIL, the second is 1
when the verification tests give the predicted colours, which they do here by
construction (the predictions are the SIL's results).

Usage: ncap_check.py NCAP.json [VERSION]  -- exits 1 on any difference, printing both;
with VERSION, also when the installed package is another version.
"""

import json
import logging
import os
import shutil
import sys
import tempfile
from importlib import metadata
from importlib.resources import files

import openpyxl
from openpyxl.styles import PatternFill

from euroncap_rating_2026 import common
from euroncap_rating_2026.crash_avoidance import data_model, matrix_processing, test_info
from euroncap_rating_2026.numeric import round_half_up

SHEET = "FC - Car & PTW pred."
TEST = "CCCscp"
# The package's own colours (common.PREDICTION_COLOR_MAP), as ARGB hex.
GREEN = "FF009933"
RED = "FFFF3333"


def kph_label(v):
    """The template's label of a speed: `20 km/h`."""
    return f"{int(round(v))} km/h"


def block_cells(ws):
    """The CCCscp block: {(vut, target) label pair: cell} of every cell in the grid."""
    start = None
    for row in ws.iter_rows(min_col=1, max_col=1):
        if row[0].value == TEST:
            start = row[0].row
            break
    if start is None:
        raise SystemExit(f"the template has no {TEST} block in '{SHEET}'")
    # Column labels (target speed) one row below, from column D; VUT speeds below in A.
    header = start + 1
    first_col = data_model.MATRIX_INDICES[TEST]["start_col"] + 1  # 1-based
    n_cols = data_model.MATRIX_INDICES[TEST]["n_cols"]
    targets = [ws.cell(header, first_col + j).value for j in range(n_cols)]
    cells = {}
    r = header + 1
    while ws.cell(r, 1).value:
        vut = ws.cell(r, 1).value
        for j, target in enumerate(targets):
            cells[(vut, target)] = ws.cell(r, first_col + j)
        r += 1
    return cells


def key_of(x):
    """The configuration and layout of a row or score."""
    return (x["layout"], x["system"], x["sensor_set"], x["ttc_threshold_s"])


def check_ranges(points, rows):
    """Our cells' ranges (standard, extended, excluded) are the package's."""
    theirs = {}
    for p in points:
        vut = p.attributes.get("VUT speed")
        target = p.attributes.get("Target speed")
        theirs[(vut, target)] = p.test_range.value.lower()
    ours = {
        (kph_label(r["vut_kph"]), kph_label(r["target_kph"])): r["range"]
        for r in rows
        if not r["excluded"]
    }
    if theirs != ours:
        diff = sorted(set(theirs.items()) ^ set(ours.items()))
        raise SystemExit(f"the grid's cells or ranges differ from the package's: {diff}")


def package_points(template, rows, workdir):
    """The package's CCCscp points (standard, extended, total) for the rows of one key."""
    wb = openpyxl.load_workbook(template)
    cells = block_cells(wb[SHEET])
    for r in rows:
        if r["excluded"]:
            continue
        cell = cells.get((kph_label(r["vut_kph"]), kph_label(r["target_kph"])))
        if cell is None:
            raise SystemExit(
                f"the template has no {TEST} cell VUT {r['vut_kph']} / target {r['target_kph']} km/h"
            )
        colour = GREEN if r["avoided"] else RED
        cell.fill = PatternFill(start_color=colour, end_color=colour, fill_type="solid")
    path = os.path.join(workdir, "filled.xlsx")
    wb.save(path)
    wb.close()
    dfs = common.read_excel_file_to_dfs(path, load_bg_colors=True)
    # As the package's test_info.compute_stage_score reads a prediction matrix: its place
    # from the values, its colours from the fills, its attributes from the values.
    values = dfs[SHEET]
    at = matrix_processing.get_matrix_indices(values, TEST)
    if not at:
        raise SystemExit(f"the package found no {TEST} matrix in the filled template")
    points = matrix_processing.get_test_matrix_from_region(
        dfs[f"{SHEET} (bg)"],
        at["start_row"],
        at["n_rows"],
        at["start_col"],
        at["n_cols"],
        TEST,
        data_model.StageSubelementKey.FC,
        attributes_df=values,
    )
    if not points:
        raise SystemExit(f"the package found no {TEST} test points in the filled template")
    check_ranges(points, rows)
    standard, extended = test_info.compute_predicted_score(TEST, points)
    total = round_half_up(standard + extended, 3)
    return round_half_up(standard, 3), round_half_up(extended, 3), total, len(points)


def main(argv):
    if len(argv) not in (2, 3):
        print(__doc__)
        return 2
    installed = metadata.version("euroncap-rating-2026")
    if len(argv) == 3 and installed != argv[2]:
        print(f"euroncap-rating-2026 {installed} is installed, the check is pinned to {argv[2]}")
        return 1
    logging.disable(logging.WARNING)
    with open(argv[1]) as f:
        report = json.load(f)
    template = str(files("data").joinpath("ca_template.xlsx"))
    bad = 0
    print(report["protocol"])
    print(f"calculator: euroncap-rating-2026 {installed}")
    print(f"{'layout':<13} {'system':<10} {'set':<4} {'ttc':>5}  ours (std + ext = pts)   package (std + ext = pts)  cells")
    with tempfile.TemporaryDirectory() as workdir:
        local = os.path.join(workdir, "ca_template.xlsx")
        shutil.copy(template, local)
        for score in report["scores"]:
            rows = [r for r in report["rows"] if key_of(r) == key_of(score)]
            std, ext, total, n = package_points(local, rows, workdir)
            ours = (score["standard_points"], score["extended_points"], score["points"])
            same = ours == (std, ext, total)
            bad += not same
            ttc = "-" if score["ttc_threshold_s"] is None else f"{score['ttc_threshold_s']:g}"
            print(
                f"{score['layout']:<13} {score['system']:<10} {score['sensor_set']:<4} {ttc:>5}  "
                f"{ours[0]:6.3f} + {ours[1]:5.3f} = {ours[2]:6.3f}   "
                f"{std:6.3f} + {ext:5.3f} = {total:6.3f}     {n:>3}  {'ok' if same else 'DIFFERENT'}"
            )
    if bad:
        print(f"{bad} configuration(s) differ from the package's points")
        return 1
    print(f"all {len(report['scores'])} scores equal the package's")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
