//! Bed analysis (STUB; the analysis helper replaces this).
