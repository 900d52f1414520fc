//! Speed profiles ω(t) with the drum angle θ(t) = ∫ω dt in closed form (no heap).
