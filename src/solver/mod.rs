//! A generic POMCPOW solver and its benchmark problems (Tiger, SimpleLightDark).
