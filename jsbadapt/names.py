"""The vocabulary of the Eq. 28 model: parameter names in the order of the vectors (``controller.md``)."""

W1_NAMES = ("z_alpha", "y_beta")
WP_NAMES = ("l_beta", "l_p", "l_q", "l_r", "l_beta_alpha", "l_r_alpha")
WQ_NAMES = ("m_alpha", "m_q", "m_alpha_dot")
WR_NAMES = ("n_beta", "n_r", "n_p", "n_p_alpha", "n_q")
W2_NAMES = WP_NAMES + WQ_NAMES + WR_NAMES
WU_NAMES = ("l_delta_a", "l_alpha_delta_a", "l_delta_r", "m_delta_e", "n_delta_a", "n_alpha_delta_a", "n_delta_r")
PLANT_ONLY_NAMES = ("y_delta_a", "y_delta_r", "z_delta_e")
INERTIA_NAMES = ("i1", "i2", "i3")
FC_NUMBERS = ("mach", "altitude_ft", "V_fps", "alpha0_deg", "theta0_deg", "g0_fps2")
