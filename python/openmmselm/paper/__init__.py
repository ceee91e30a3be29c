"""The reproduction of the paper's Section 5.5: rods (the rod scene, its System and integrators), analysis
(the measurements behind Figs. 12-16), continuum (the plane-averaged mode's Stokes flow and autocorrelation for
Figs. 12 and 15), rodreport (from recorded runs to those figures) and report (the HTML page). analysis,
continuum, report and rodreport import without OpenMM."""
