//! MiRo-E vision core (being written).
