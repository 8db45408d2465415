//! The mock_miro node's interface: its parameter struct and the topics and services it uses.
