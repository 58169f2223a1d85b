//! Reports: CSV, JSON summary, SVG plots, the reproduction report.
