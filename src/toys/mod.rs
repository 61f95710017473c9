//! The simulation-2 environments: Circle, Driving (toy lanes), Robot (reaching).
