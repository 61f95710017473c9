//! The human model family of eqs. I2-I4: pi_H(s, z), g_s, g_l, and the likelihood of a human action.
