"""The Conditional Embedding (CE) model: networks, negative-sampling training, offline
metrics, and the ranking the pair policies use.

config.py     CEConfig (paper Table I), PretrainConfig
inputs.py     per-element features and the canonical order of G
networks.py   centre and context networks, `CEModel.affinity`
loss.py       negative sampling and the weighted objective
data.py       dataset scenarios in memory, the split
protocols.py  paper / twin-free / unseen-table splits, the held-out rule
train.py      `train` / `fit`, checkpoints every epoch, resume
checkpoint.py saving and loading, `CheckpointError`
pretrain.py   occupancy pretraining of the map encoder
ranking.py    `rank`, `ranked_pairs`
metrics.py    top-k, random baseline, P/R/F1, AUC, average precision (numpy only)
calibration.py  thresholds calibrated on held-out objects
evaluate.py   `evaluate_model` (what `cograsp evaluate-model` runs)
held_out.py   a model's own parts of its dataset, a part as a split file (`cograsp held-out`)
report.py     markdown report, ROC, precision-recall, affinity heat-map, training curves
"""
