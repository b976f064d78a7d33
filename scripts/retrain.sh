#!/usr/bin/env bash
# The bundled CE model from scratch, under an honest protocol, with its evaluation records:
#   data (train, generalization) -> occupancy-pretrained encoder on the protocol's training
#   part -> CE training -> the model exported (fp16) to assets/models/ce_NAME.pt -> offline
#   metrics of that file (the protocol's test part; generalization with thresholds calibrated
#   leave-one-object-out) recorded under docs/results/, README table and RESULTS.md rendered.
# Every step resumes or is skipped when its output is there, so after a kill (or the end of
# a session) the same command continues. About 1 h of generation on 2 cores, 7 min of
# pretraining and about 50 min of training per protocol on one core.
#
#   bash scripts/retrain.sh [PROTOCOL] [EPOCHS]     (default: twin-free 83)
#
# Variants (environment): RADIAL=1 labels both splits with the radial formation modes
# (`generate --radial`: data/*_radial.h5); MAP_SIZE=N trains the encoder and the CE model at
# N px (the stored 224-px maps are resized; 128 ranks faster). NAME is then
# PROTOCOL_radial_N (the parts that apply), so the bundled ce_PROTOCOL.pt is not replaced.
set -euo pipefail
cd "$(dirname "$0")/.."
source scripts/env.sh

PROTOCOL=${1:-twin-free}
EPOCHS=${2:-83}
RADIAL=${RADIAL:-}
MAP_SIZE=${MAP_SIZE:-224}
C=.venv/bin/cograsp
LABELS=() DATA=data/train.h5 GENERAL=data/generalization.h5 NAME=$PROTOCOL
if [ -n "$RADIAL" ]; then
  LABELS=(--radial) DATA=data/train_radial.h5 GENERAL=data/generalization_radial.h5 NAME=${NAME}_radial
fi
[ "$MAP_SIZE" = 224 ] || NAME=${NAME}_${MAP_SIZE}
RUN=runs/ce_${NAME}
ENCODER=runs/occupancy_${NAME}.pt
RESULTS=docs/results
mkdir -p data runs "$RESULTS"

"$C" generate --split train "${LABELS[@]}" --out "$DATA" --json > "${DATA%.h5}.generate.json"
"$C" generate --split generalization "${LABELS[@]}" --out "$GENERAL" --json > "${GENERAL%.h5}.generate.json"
[ -f "$ENCODER" ] || "$C" pretrain-map --data "$DATA" --out "$ENCODER" --protocol "$PROTOCOL" --map-size "$MAP_SIZE" --json > "$ENCODER.log"
"$C" train --data "$DATA" --out "$RUN" --protocol "$PROTOCOL" --epochs "$EPOCHS" --map-size "$MAP_SIZE" --map-encoder-weights "$ENCODER" --json > "$RUN.train.json"
MODEL=assets/models/ce_${NAME}.pt
[ -f "$MODEL" ] || "$C" export-model --model "$RUN/model.pt" --out "$MODEL" --json > /dev/null
"$C" record-result "offline_${NAME}_test" --compare in_distribution \
  --title "Offline, train's held-out test part under ${PROTOCOL} (ce_${NAME}.pt)" \
  --run "$C" evaluate-model --data "$DATA" --model "$MODEL" --split test --json
"$C" record-result "offline_${NAME}_generalization" --compare generalization \
  --title "Offline, generalization: novel objects (ce_${NAME}.pt)" \
  --run "$C" evaluate-model --data "$GENERAL" --model "$MODEL" --split all --calibrate-by object --json
"$C" render-results
echo "done: $MODEL; records in $RESULTS/offline_${NAME}_*.json, README table and docs/RESULTS.md rendered" >&2
