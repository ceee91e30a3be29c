"""Physical constants in OpenMM's units (nm, ps, Da, kJ/mol, K), without importing OpenMM, so that the
analysis of saved data runs where OpenMM is not installed."""

#: The molar gas constant in kJ/(mol K), openmm.unit.MOLAR_GAS_CONSTANT_R (test_models checks it against
#: OpenMM): kT = BOLTZMANN * T in OpenMM's energy unit.
BOLTZMANN = 0.00831446261815324
#: Density of water at 298 K (Da/nm^3), i.e. 1000 kg/m^3.
WATER_DENSITY = 602.2
#: Viscosity of water at 298 K (Da/(nm ps)), i.e. 1 mPa s.
WATER_VISCOSITY = 602.2
