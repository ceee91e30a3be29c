"""Reusable physics: models (shells and trimers of the paper's Section 5, water channels), mobility (the
steady probe and the protocols that measure mobilities), hydrodynamics (the theories they are compared with:
Stokes, Perrin, Chwang-Wu, the wall corrections) and constants (in OpenMM's units). hydrodynamics and
constants import without OpenMM."""
