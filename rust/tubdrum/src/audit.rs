//! Design audit: suspension geometry, the paper's layout rules, layout optimisation.
