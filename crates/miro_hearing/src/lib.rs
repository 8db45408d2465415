//! MiRo-E hearing core (being written).
