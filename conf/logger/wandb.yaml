# CSV plus an offline W&B run in the run directory (`wandb sync <run dir>/wandb/offline-run-*`).
backends: [wandb]
project: empower-rl
group: null               # default: the experiment, or <reward>-<env>
tags: []                  # added to the tags made from Hydra's runtime choices
