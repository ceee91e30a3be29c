"""The reproduction of the paper's Section 5.5: rods (the rod scene, its System and integrators), analysis
(the measurements behind Figs. 12-16), rodreport (from recorded runs to those figures) and report (the HTML
page). analysis, report and rodreport import without OpenMM."""
