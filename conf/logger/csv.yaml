# CSV only: <run dir>/csv/scalars/<metric>.csv
backends: []
project: empower-rl
group: null
tags: []
