//! The mock_cameras node's interface: its parameter struct and the topics and services it uses.
