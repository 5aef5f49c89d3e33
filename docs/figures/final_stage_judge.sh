#!/bin/sh
# Regenerates docs/figures/final_stage_judge.md and final_stage_judge.csv: the final-stage
# variants judged by prediction on the paper's-material study (docs/reports/final_stage.md, "Judged by
# prediction"). From the repository root, after building final_stage_judge and the study's
# report (docs/figures/paper_material/points.csv, from `grandis report`):
#   sh docs/figures/final_stage_judge.sh
set -e
bin=${GRANDIS_BIN_DIR:-build/release/bin}
fig=docs/figures
"$bin/final_stage_judge" $fig/paper_material/points.csv benchmarks/study/paper_material/points $fig > $fig/final_stage_judge.md
