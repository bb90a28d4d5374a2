//! Exports (STUB; the analysis helper replaces this).
