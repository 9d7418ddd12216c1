# DIAYN together with the paper's Empowerment+ICM (its Figure 5). The paper does not give the
# mix: here the adaptive ICM/empowerment pair as in reward=empowerment_icm, plus DIAYN with a
# constant weight 1 on its normalized reward (each component is divided by its running std).
defaults:
  - empowerment_icm
  - diayn
  - _self_
weights:
  diayn: 1.0
