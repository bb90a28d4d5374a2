//! The wire format of a job (STUB; the spec helper replaces this).
