#!/usr/bin/env bash
# Renders the plots the guide shows: runs the scenarios whose plots matter
# into a scratch folder and turns the SVGs the testbed writes into the PNGs
# under docs/src/images/. Same scenarios and seeds, same pictures.
#
#   docs/render-plots.sh           all of them
#
# Needs rsvg-convert (Debian's librsvg2-bin: apt-get install librsvg2-bin).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
images="$root/docs/src/images"
width=900   # pixels; the SVGs' aspect ratio is kept

command -v rsvg-convert >/dev/null 2>&1 || {
    echo "render-plots: rsvg-convert not found; apt-get install librsvg2-bin" >&2
    exit 1
}
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
mkdir -p "$images"
cd "$scratch"
ln -s "$root/scenarios" scenarios
testbed() { "$root/bin/testbed" "$@" >/dev/null; }

# svg FILE NAME: docs/src/images/NAME.png from the run's FILE.
png() {
    rsvg-convert --width "$width" --keep-aspect-ratio --background-color white "$1" -o "$images/$2.png"
    echo "docs/src/images/$2.png" >&2
}

testbed run scenarios/impact_at_0deg.toml
png runs/impact_at_0deg/angle.svg impact_at_0deg_angle

testbed run scenarios/paper_table2.toml --variant nonlinear_kf
png runs/paper_table2/nonlinear_kf/cm_position.svg paper_table2_nonlinear_kf_cm_position

testbed run scenarios/bear_balance.toml --variant rapier_kf
png runs/bear_balance/rapier_kf/cm_position.svg bear_balance_rapier_kf_cm_position

testbed run scenarios/bear_impact.toml
png runs/bear_impact/imu_kf_impact_aware/cm_position.svg bear_impact_cm_position
png runs/bear_impact/post_strike.svg bear_impact_post_strike

# The struck BEAR drawn from its MCAP recording (what test_mcap_picture.py
# draws and compares with this picture).
testbed run scenarios/bear_impact.toml --variant imu_kf --record mcap --record-every 10 --out mcap
(cd "$root/tests/python" && "$root/.venv/bin/python" -c \
    'import sys, mcap_picture as m, test_mcap_picture as t; m.render(sys.argv[1], t.T_S, sys.argv[2], t.TITLE)' \
    "$scratch/mcap/bear_impact/imu_kf/run.mcap" "$images/bear_impact_mcap_frame.png")
echo "docs/src/images/bear_impact_mcap_frame.png" >&2

testbed run scenarios/nav_gps_outage.toml --variant single_1 --variant extended_10
png runs/nav_gps_outage/single_1/errors.svg nav_gps_outage_single_1_errors
png runs/nav_gps_outage/extended_10/errors.svg nav_gps_outage_extended_10_errors
