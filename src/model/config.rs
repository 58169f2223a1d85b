//! TOML config files (INTERFACE.md): parsing, validation, writing back.
