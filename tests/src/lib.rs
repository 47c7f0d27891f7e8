//! Shared helpers for the integration tests and the `agreement` binary.
