# 3-RRR control model 'theoretical'. Lengths in mm, angles in degrees (stage frame for alpha,
# platform frame for beta). elbow is the working mode of eq. (6): +1 puts B_i counter-clockwise
# of the line A_i C_i. alpha = beta = [210, 330, 90] deg is the paper's [7pi/6, 11pi/6, pi/2].
name: theoretical
description: "Table 4 of Yao et al. (2018): the stage as designed."
chains:
  - {a_mm: 245.0, b_mm: 242.0, h_mm: 112.0, d_mm: 400.0, alpha_deg: 210.0, beta_deg: 210.0, zero_offset_deg: 0.0, elbow: 1}
  - {a_mm: 245.0, b_mm: 242.0, h_mm: 112.0, d_mm: 400.0, alpha_deg: 330.0, beta_deg: 330.0, zero_offset_deg: 0.0, elbow: 1}
  - {a_mm: 245.0, b_mm: 242.0, h_mm: 112.0, d_mm: 400.0, alpha_deg: 90.0, beta_deg: 90.0, zero_offset_deg: 0.0, elbow: 1}
