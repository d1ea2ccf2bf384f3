# 3-RRR control model 'modified-1'. Lengths in mm, angles in degrees (stage frame for alpha,
# platform frame for beta). elbow is the working mode of eq. (6): +1 puts B_i counter-clockwise
# of the line A_i C_i. alpha = beta = [210, 330, 90] deg is the paper's [7pi/6, 11pi/6, pi/2].
name: modified-1
description: "Table 5 of Yao et al. (2018), control model 1, as printed."
chains:
  - {a_mm: 243.0, b_mm: 242.0, h_mm: 110.0, d_mm: 400.0, alpha_deg: 210.0, beta_deg: 210.0, zero_offset_deg: 0.0, elbow: 1}
  - {a_mm: 245.0, b_mm: 241.0, h_mm: 110.0, d_mm: 400.0, alpha_deg: 330.0, beta_deg: 330.0, zero_offset_deg: 0.0, elbow: 1}
  - {a_mm: 245.0, b_mm: 241.0, h_mm: 110.0, d_mm: 400.0, alpha_deg: 90.0, beta_deg: 90.0, zero_offset_deg: 0.0, elbow: 1}
