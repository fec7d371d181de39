"""The report's sections, in page order; each module's `build(inputs)` returns its
Section, and `checks(inputs)` (where it has any) the rows it adds to the dashboard."""
