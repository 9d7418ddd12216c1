# CSV plus TensorBoard event files in <run dir>/tensorboard.
backends: [tensorboard]
project: empower-rl
group: null
tags: []
