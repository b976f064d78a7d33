#!/usr/bin/env bash
# The bundled CE model from scratch, under an honest protocol, with its evaluation records:
#   data (train, generalization) -> occupancy-pretrained encoder on the protocol's training
#   part -> CE training -> the model exported (fp16) to assets/models/ce_PROTOCOL.pt -> offline
#   metrics of that file (the protocol's test part; generalization with thresholds calibrated
#   leave-one-object-out) recorded under docs/results/, README table and RESULTS.md rendered.
# Every step resumes or is skipped when its output is there, so after a kill (or the end of
# a session) the same command continues. About 1 h of generation on 2 cores, 7 min of
# pretraining and about 50 min of training per protocol on one core.
#
#   bash scripts/retrain.sh [PROTOCOL] [EPOCHS]     (default: twin-free 83)
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh

PROTOCOL=${1:-twin-free}
EPOCHS=${2:-83}
C=.venv/bin/cograsp
RUN=runs/ce_${PROTOCOL}
ENCODER=runs/occupancy_${PROTOCOL}.pt
RESULTS=docs/results
mkdir -p data runs "$RESULTS"

"$C" generate --split train --out data/train.h5 --json > data/train.generate.json
"$C" generate --split generalization --out data/generalization.h5 --json > data/generalization.generate.json
[ -f "$ENCODER" ] || "$C" pretrain-map --data data/train.h5 --out "$ENCODER" --protocol "$PROTOCOL" --json > "$ENCODER.log"
"$C" train --data data/train.h5 --out "$RUN" --protocol "$PROTOCOL" --epochs "$EPOCHS" --map-encoder-weights "$ENCODER" --json > "$RUN.train.json"
MODEL=assets/models/ce_${PROTOCOL}.pt
[ -f "$MODEL" ] || "$C" export-model --model "$RUN/model.pt" --out "$MODEL" --json > /dev/null
"$C" record-result "offline_${PROTOCOL}_test" --compare in_distribution \
  --title "Offline, train's held-out test part under ${PROTOCOL} (ce_${PROTOCOL}.pt)" \
  --run "$C" evaluate-model --data data/train.h5 --model "$MODEL" --split test --json
"$C" record-result "offline_${PROTOCOL}_generalization" --compare generalization \
  --title "Offline, generalization: novel objects (ce_${PROTOCOL}.pt)" \
  --run "$C" evaluate-model --data data/generalization.h5 --model "$MODEL" --split all --calibrate-by object --json
"$C" render-results
echo "done: $MODEL; records in $RESULTS/offline_${PROTOCOL}_*.json, README table and docs/RESULTS.md rendered" >&2
