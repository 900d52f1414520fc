//! Unbalance response: steady state at coordinates, points and supports; batched sweeps.
