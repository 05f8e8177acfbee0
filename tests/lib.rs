//! End-to-end tests across the artic binaries live in `tests/tests/`.
//! Until the IPC and supervisor issues they exercise the `artic` CLI.
