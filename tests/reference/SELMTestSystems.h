#ifndef SELM_TEST_SYSTEMS_H_
#define SELM_TEST_SYSTEMS_H_

// Systems and contexts shared by the platform-kernel tests.

#include "OpenMM.h"
#include "SELMChannelIntegrator.h"
#include <memory>
#include <string>
#include <vector>

extern "C" void registerSELMReferenceKernelFactories();
extern "C" void registerSELMCpuKernelFactories();

namespace SELM {
namespace Test {

/** Loads OpenMM's own plugins first (so CPU exists), then registers the SELM kernels on every platform. */
inline void loadPlugins() {
    static bool loaded = false;
    if (!loaded) {
        OpenMM::Platform::loadPluginsFromDirectory(OpenMM::Platform::getDefaultPluginsDirectory());
        registerSELMReferenceKernelFactories();
        registerSELMCpuKernelFactories();
        loaded = true;
    }
}

/** The platforms every kernel test runs on. */
inline std::vector<std::string> platformNames() { return {"Reference", "CPU"}; }

struct Channel {
    int nx, ny, nz;
    double h;
    double lx() const { return nx * h; }
    double ly() const { return ny * h; }
    double lz() const { return nz * h; }
};

/** A System whose box matches the channel, with a harmonic trap (stiffness K, kJ/mol/nm^2) around each given centre. */
inline std::unique_ptr<OpenMM::System> trappedParticles(const Channel& c, const std::vector<OpenMM::Vec3>& centres, double mass, double K) {
    auto system = std::make_unique<OpenMM::System>();
    system->setDefaultPeriodicBoxVectors(OpenMM::Vec3(c.lx(), 0, 0), OpenMM::Vec3(0, c.ly(), 0), OpenMM::Vec3(0, 0, c.lz()));
    auto* trap = new OpenMM::CustomExternalForce("0.5*K*((x-x0)^2+(y-y0)^2+(z-z0)^2)");
    trap->addGlobalParameter("K", K);
    trap->addPerParticleParameter("x0");
    trap->addPerParticleParameter("y0");
    trap->addPerParticleParameter("z0");
    for (const OpenMM::Vec3& r : centres)
        trap->addParticle(system->addParticle(mass), {r[0], r[1], r[2]});
    system->addForce(trap);
    return system;
}

/**
 * A fixed particle, then one coupled bead (mass 1000 Da) driven by a uniform force (fx, fy, fz) set through global
 * parameters: the particle a message names is the System's index, not the coupled one's.
 */
inline std::unique_ptr<OpenMM::System> drivenBead(const Channel& c) {
    auto system = std::make_unique<OpenMM::System>();
    system->setDefaultPeriodicBoxVectors(OpenMM::Vec3(c.lx(), 0, 0), OpenMM::Vec3(0, c.ly(), 0), OpenMM::Vec3(0, 0, c.lz()));
    system->addParticle(0.0);
    system->addParticle(1000.0);
    auto* drive = new OpenMM::CustomExternalForce("-fx*x-fy*y-fz*z");
    for (const char* p : {"fx", "fy", "fz"})
        drive->addGlobalParameter(p, 0.0);
    drive->addParticle(1, {});
    system->addForce(drive);
    return system;
}

inline std::unique_ptr<SELMChannelIntegrator> waterIntegrator(const Channel& c, double dt, double drag, double temperature = 298.15) {
    return std::make_unique<SELMChannelIntegrator>(dt, temperature, std::vector<int>{c.nx, c.ny, c.nz}, c.h, 602.2, 602.2, drag);
}

} // namespace Test
} // namespace SELM

#endif
