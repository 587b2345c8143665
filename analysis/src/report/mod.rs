//! The report: analyze every run and write REPORT.md with its figures.

pub mod figures;
