# yaml-language-server: $schema=../schemas/scenario.schema.json
# Gierlak (2021), "knowledge of the stiffness coefficient of the environment is not required"
# (Sections 4 and 5): the surface keeps K_e = 10000 N/m (Table A1) while the law's nominal
# stiffness, used only in the predicted deformation delta_0 = F_end / K_e_nom of (7), is
# 20000 N/m. The claim is stability, not zero error: on the flat surface, s_n = 0 in (10) gives
# F_end - F_en = w_delta K_e dh / (K_e + w_delta), dh = F_end (1 / K_e - 1 / K_e_nom) [m] the
# error of the predicted deformation, the same series spring as in the depression (the nominal
# plane is off by dh). Here dh = +0.5 mm: F_en = 7.5 N at F_end = 10 N. The run
# ends before the depression (reached at about 30 s).
extends: gierlak2021_depression
name: gierlak2021_stiffness_high
description: Nominal K_e = 20000 N/m on a 10000 N/m surface (Gierlak 2021, K_e not required).
duration: 28.0                       # [s]
overrides:
  - controller.stack.levels[0].tasks[0].stiffness=20000.0
