// Four particles in harmonic traps in a small water channel, moved by SELMChannelIntegrator: their mean
// <(x - x0)^2> over the three axes against equipartition, kT/K. The integrator's position is Gibbs-Boltzmann
// distributed exactly for a harmonic trap at omega0 dt < 2 (here 0.97), so the ratio is 1 within its standard
// error (batch means over 20 blocks, about 1%); exits 1 if it is off by more than 4 standard errors, or if
// the run is too short for a standard error under 5%.
//
//   trapped_particle [PLUGIN_DIR]      (default: the kernel plugins of the installation it was built against)
#include "SELMChannelIntegrator.h"
#include "OpenMM.h"
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

int main(int argc, char* argv[]) {
    const std::string pluginDir = argc > 1 ? argv[1] : SELM_PLUGIN_DIR;
    // OpenMM's own plugins (the CPU platform) first, so that openmm-selm's register kernels on every platform;
    // an empty directory: openmm-selm's plugins were installed with OpenMM's.
    OpenMM::Platform::loadPluginsFromDirectory(OpenMM::Platform::getDefaultPluginsDirectory());
    if (!pluginDir.empty())
        OpenMM::Platform::loadPluginsFromDirectory(pluginDir);
    for (const std::string& failure : OpenMM::Platform::getPluginLoadFailures())
        std::fprintf(stderr, "plugin load failure: %s\n", failure.c_str());

    const int nx = 8, ny = 8, nz = 6;               // cells of h = 1 nm; walls at z = 0 and z = 6 nm
    const double temperature = 298.15, mass = 2000.0, K = 300.0, stepSize = 2.5;   // K, Da, kJ/mol/nm^2, ps
    const double kT = 0.00831446261815324 * temperature;
    const double centres[4][3] = {{2, 2, 3}, {6, 6, 3}, {2, 6, 2}, {6, 2, 4}};

    OpenMM::System system;
    system.setDefaultPeriodicBoxVectors(OpenMM::Vec3(nx, 0, 0), OpenMM::Vec3(0, ny, 0), OpenMM::Vec3(0, 0, nz));
    auto* trap = new OpenMM::CustomExternalForce("0.5*K*((x-x0)^2+(y-y0)^2+(z-z0)^2)");
    trap->addGlobalParameter("K", K);
    trap->addPerParticleParameter("x0");
    trap->addPerParticleParameter("y0");
    trap->addPerParticleParameter("z0");
    std::vector<OpenMM::Vec3> positions;
    for (const auto& c : centres) {
        trap->addParticle(system.addParticle(mass), {c[0], c[1], c[2]});
        positions.emplace_back(c[0], c[1], c[2]);
    }
    system.addForce(trap);

    SELM::SELMChannelIntegrator integrator(stepSize, temperature, {nx, ny, nz}, 1.0, 602.2, 602.2, 2e4);
    integrator.setRandomNumberSeed(7);
    OpenMM::Context context(system, integrator, OpenMM::Platform::getPlatformByName("Reference"));
    context.setPositions(positions);
    integrator.step(200);

    const int blocks = 20, framesPerBlock = 100, stride = 10;
    std::vector<double> blockMeans;
    for (int b = 0; b < blocks; b++) {
        double sum = 0;
        for (int f = 0; f < framesPerBlock; f++) {
            integrator.step(stride);
            const std::vector<OpenMM::Vec3> x = context.getState(OpenMM::State::Positions).getPositions();
            for (int i = 0; i < 4; i++)
                for (int k = 0; k < 3; k++)
                    sum += (x[i][k] - centres[i][k]) * (x[i][k] - centres[i][k]);
        }
        blockMeans.push_back(sum / (12.0 * framesPerBlock) / (kT / K));
    }
    double mean = 0, variance = 0;
    for (double m : blockMeans)
        mean += m / blocks;
    for (double m : blockMeans)
        variance += (m - mean) * (m - mean) / (blocks - 1);
    const double standardError = std::sqrt(variance / blocks);
    std::printf("<(x - x0)^2> / (kT/K) = %.4f +- %.4f (kT/K = %.5f nm^2, %d steps of %g ps on %s)\n", mean, standardError,
                kT / K, blocks * framesPerBlock * stride, stepSize, context.getPlatform().getName().c_str());
    if (!(standardError < 0.05) || std::fabs(mean - 1) > 4 * standardError) {
        std::printf("FAILED: not 1 within 4 standard errors\n");
        return 1;
    }
    std::printf("OK: equipartition within %.1f standard errors\n", std::fabs(mean - 1) / standardError);
    return 0;
}
