# DIAYN together with the paper's Empowerment+ICM (its Figure 5). The paper does not give the
# mix: here the adaptive ICM/empowerment pair exactly as in reward=empowerment_icm, plus DIAYN
# with a constant weight 1 on its normalized reward (each component is divided by its running std).
# diayn comes first: each file starts from reward=none (adaptive: null), so the one listed last
# decides `adaptive`, and it must be empowerment_icm's (tests/test_figures.py holds them equal).
defaults:
  - diayn
  - empowerment_icm
  - _self_
weights:
  diayn: 1.0
