# CSV plus an offline W&B run in the run directory (`wandb sync <run dir>/wandb/offline-run-*`).
backends: [wandb]
mode: offline             # offline | online | disabled; the WANDB_MODE variable wins when set
project: empower-rl
group: null               # the figure (default: the experiment, else the env); the W&B group
                          # adds the algorithm, reward and bound: one group per curve
tags: []                  # added to the tags made from Hydra's runtime choices
