#!/usr/bin/env bash
# Regenerates the README's images with the commands the README lists:
#   docs/fig07_path.png       Fig. 7 of `avsc run paper`
#   docs/animation_frame.png  the frame at t = 5 s of `avsc animate runs/paper`
#   docs/tune_5kg_*.png       the figures of the 5 kg example of "Tuning the gains"
#   docs/tune_payload_robust_plants.png  its --robust 8 example
#   docs/h_axis_divergence.png, docs/envelope_paper-intrude*.png  "Avoidance where it matters"
set -euo pipefail
cd "$(dirname "$0")/.."
avsc run paper --out runs/paper
avsc animate runs/paper
avsc animate runs/paper --still 5.0
cp runs/paper/fig07_path.png docs/fig07_path.png
cp runs/paper/animation_frame.png docs/animation_frame.png
I=0.10416666666666667
avsc tune paper --set 'robot.link_masses=[5,5,5]' --set "robot.link_inertias=[$I,$I,$I]" --trials 200 --out runs/tune-5kg
for f in history params default_vs_tuned; do cp "runs/tune-5kg/$f.png" "docs/tune_5kg_$f.png"; done
avsc tune paper-payload --robust 8 --trials 120 --out runs/tune-payload-robust
cp runs/tune-payload-robust/plants.png docs/tune_payload_robust_plants.png
python docs/h_axis_divergence.py
avsc envelope paper-intrude --out runs/envelope-paper-intrude -q
avsc envelope paper-intrude-1khz --out runs/envelope-paper-intrude-1khz -q
cp runs/envelope-paper-intrude/envelope_map.png docs/envelope_paper-intrude.png
cp runs/envelope-paper-intrude-1khz/envelope_map.png docs/envelope_paper-intrude-1khz.png
ls -l docs/*.png
