#include "selm/ChannelDynamics.h"
#include <cmath>
#include <cstring>
#include <istream>
#include <limits>
#include <openmm/OpenMMException.h>
#include <ostream>
#include <sstream>

namespace SELM {

using OpenMM::OpenMMException;
using OpenMM::Vec3;

namespace {
// Serially there is nothing to overlap with; WhenItPays holds on two-thread teams only (see FluidOverlap).
FluidOverlap fluidOverlapFor(const Execution& e) {
    if (e.threads <= 1 || (e.fluidOverlap == FluidOverlap::WhenItPays && e.threads != 2))
        return FluidOverlap::Never;
    return e.fluidOverlap;
}
} // namespace

ChannelDynamics::ChannelDynamics(const ChannelParameters& parameters, const std::vector<double>& masses, std::uint64_t seed, const Execution& execution)
    : parallel_(execution.threads), fluidOverlap_(fluidOverlapFor(execution)), params_(parameters), grid_(parameters.grid),
      transforms_((parameters.validate(), parameters.grid), execution.planning, parallel_), projection_(transforms_, parallel_), random_(seed),
      fluid_(parameters.grid), thermalForcing_(parameters.grid), secondForcing_(parameters.grid), work_(parameters.grid) {
    for (std::size_t i = 0; i < masses.size(); i++) {
        if (masses[i] < 0.0 || !std::isfinite(masses[i])) {
            std::ostringstream m;
            m << "SELMChannelIntegrator: particle " << i << " has mass " << masses[i] << " Da; masses must be >= 0 (0 marks a fixed particle)";
            throw OpenMMException(m.str());
        }
        if (masses[i] > 0.0) {
            coupled_.push_back((int) i);
            mass_.push_back(masses[i]);
            inverseMass_.push_back(1.0 / masses[i]);
        }
    }
    fluidStepTask_.dynamics = this;
    slipFluidNormals_.resize(grid_.numFaces());
    particleNormals_.resize(3 * coupled_.size());
    slipNormals_.resize(3 * coupled_.size());
    buildSchemes();
    sampleFluidEquilibrium();
}

ChannelDynamics::~ChannelDynamics() {
    // The task uses the members destroyed next; what it threw no longer matters.
    if (fluidStepRunning_)
        try {
            parallel_.finishBackground();
        } catch (...) {
        }
}

namespace {
void addToRunningAverage(double& average, double sample) { average = (average == 0.0 ? sample : 0.9 * average + 0.1 * sample); }
} // namespace

void ChannelDynamics::OverlapTiming::stepStarts() {
    if (lastEndValid)
        addToRunningAverage(betweenSteps, std::chrono::duration<double>(std::chrono::steady_clock::now() - lastEnd).count());
    lastEndValid = false;  // set again once the step has completed
}

void ChannelDynamics::OverlapTiming::stepEnds() {
    lastEnd = std::chrono::steady_clock::now();
    lastEndValid = true;
}

void ChannelDynamics::OverlapTiming::fluidStepTook(double seconds) { addToRunningAverage(fluidStep, seconds); }

void ChannelDynamics::pauseSteps() {
    overlapTiming_.lastEndValid = false;
    finishFluidStep();
}

void ChannelDynamics::finishFluidStep() const {
    if (!fluidStepRunning_)
        return;
    fluidStepRunning_ = false;
    parallel_.finishBackground();
    checkFluidFinite(fluidStepTask_.step);
}

void ChannelDynamics::buildSchemes() {
    checkStabilityLimits();
    forcing_ = ThermalForcing::create(params_.thermalForcing, transforms_);
    fluidNormals_.resize(forcing_->numNormals());
    const PeskinKernel kernel(params_.kernel);
    for (const auto* c : {coupling_.get(), couplingPlus_.get(), couplingMinus_.get()})
        if (c != nullptr)
            retiredCouplingSeconds_ += c->seconds();
    coupling_ = std::make_unique<KernelCoupling>(grid_, kernel, parallel_);
    couplingPlus_ = std::make_unique<KernelCoupling>(grid_, kernel, parallel_);
    couplingMinus_ = std::make_unique<KernelCoupling>(grid_, kernel, parallel_);
    fluidScheme_ = FluidScheme::create(params_, transforms_, projection_, parallel_);
    exchange_ = DragExchange::create(params_, *coupling_, projection_);
    steady_.reset();
    explicitLimitChecked_ = false;
}

void ChannelDynamics::setParameters(const ChannelParameters& p) {
    p.validate();
    if (p.grid != grid_)
        throw OpenMMException("SELMChannelIntegrator: gridSize and gridSpacing cannot change once a Context exists; create a new Context");
    if (p == params_)
        return;  // the kernel hands over the parameters every step; a running fluid step goes on
    finishFluidStep();
    params_ = p;
    buildSchemes();
}

ChannelStokesSolver& ChannelDynamics::steadySolver() {
    if (!steady_)
        steady_ = std::make_unique<ChannelStokesSolver>(transforms_, 0.0, params_.fluidViscosity, parallel_);
    return *steady_;
}

void ChannelDynamics::checkStabilityLimits() const {
    const ChannelParameters& p = params_;
    if (p.fluidScheme == FluidSchemeType::EulerMaruyama) {
        const double limit = 1.0 / 6.0;
        const double number = p.kinematicViscosity() * p.timeStep / (grid_.h * grid_.h);
        if (number > limit) {
            std::ostringstream m;
            m << "SELMChannelIntegrator: fluid scheme 'euler-maruyama' is unstable at this step: nu*dt/h^2 = " << number
              << " exceeds its limit 1/6 (stepSize <= h^2/(6 nu) = " << limit * grid_.h * grid_.h / p.kinematicViscosity()
              << " ps). Use the fluid scheme 'crank-nicolson', which is stable at every step.";
            throw OpenMMException(m.str());
        }
    }
    if (p.exchangeScheme == ExchangeSchemeType::Explicit && !coupled_.empty()) {
        // Configuration-independent part. By interlacing, lambda_max(W) of any configuration is at least that of
        // the 3 x 3 block of any one particle, which is at least the smallest single-particle value over the
        // positions in a cell mid-channel (it only grows near the walls): if even that is past the limit, every
        // configuration is, and the scheme is refused now.
        double maxInverseMass = 0.0;
        for (double im : inverseMass_)
            maxInverseMass = std::max(maxInverseMass, im);
        double lambda = 1e300;
        KernelCoupling single(grid_, PeskinKernel(p.kernel));
        SlipResponse response(single, const_cast<PressureProjection&>(projection_), p.fluidDensity);
        for (double a : {0.0, 0.25, 0.5})
            for (double b : {0.0, 0.25, 0.5})
                for (double c : {0.0, 0.25, 0.5}) {
                    single.locate({Vec3((2 + a) * grid_.h, (2 + b) * grid_.h, (std::floor(0.5 * grid_.nz) + c) * grid_.h)});
                    lambda = std::min(lambda, response.largestEigenvalue({maxInverseMass}));
                }
        const double number = p.drag * p.timeStep * lambda;
        if (number >= 2.0) {
            std::ostringstream m;
            m << "SELMChannelIntegrator: exchange scheme 'explicit' is unstable at this drag and step for any configuration: "
              << "drag*dt*lambda_max(W) >= " << number << " must be < 2 (W = 1/m + Gamma P Gamma^T/(rho h^3), here for one particle "
              << "of the smallest mass; stepSize must be < " << 2.0 / (p.drag * lambda) << " ps, i.e. drag*dt/m < " << 2.0 / (lambda / maxInverseMass)
              << ", and less where kernels overlap). Use the exchange scheme 'midpoint' (the default) or 'backward-euler', which are stable "
              << "for any drag.";
            throw OpenMMException(m.str());
        }
    }
}

void ChannelDynamics::checkExplicitExchangeLimit(const std::vector<Vec3>& positions) {
    finishFluidStep();
    if (params_.exchangeScheme != ExchangeSchemeType::Explicit || coupled_.empty())
        return;
    std::vector<Vec3> coupledPositions(coupled_.size());
    for (std::size_t p = 0; p < coupled_.size(); p++) {
        coupledPositions[p] = positions[coupled_[p]];
        checkInsideChannel(coupled_[p], coupledPositions[p], "before the first step");
    }
    coupling_->locate(coupledPositions);
    SlipResponse response(*coupling_, projection_, params_.fluidDensity);
    const double lambda = response.largestEigenvalue(inverseMass_);
    const double number = params_.drag * params_.timeStep * lambda;
    if (number >= 2.0) {
        std::ostringstream m;
        m << "SELMChannelIntegrator: exchange scheme 'explicit' is unstable for this configuration: drag*dt*lambda_max(W) = " << number
          << " must be < 2 (W = 1/m + Gamma P Gamma^T/(rho h^3) with the kernels' overlaps; here stepSize < " << 2.0 / (params_.drag * lambda)
          << " ps). Use the exchange scheme 'midpoint' (the default) or 'backward-euler', which are stable for any drag.";
        throw OpenMMException(m.str());
    }
    explicitLimitChecked_ = true;
}

void ChannelDynamics::checkInsideChannel(int particle, const Vec3& r, const char* when) const {
    if (!(r[2] > 0.0 && r[2] < grid_.lengthZ())) {
        std::ostringstream m;
        m << "SELMChannelIntegrator: particle " << particle << " is outside the channel " << when << " (step " << stepCount_ << "): z = " << r[2]
          << " nm, but coupled particles must stay within 0 < z < " << grid_.lengthZ()
          << " nm (walls at z = 0 and z = Nz*h). Keep particles off the walls with a wall repulsion (CustomExternalForce) or use a smaller step.";
        throw OpenMMException(m.str());
    }
}

void ChannelDynamics::checkFinite(const std::vector<Vec3>& positions, const std::vector<Vec3>& velocities) const {
    for (int i : coupled_)
        for (int c = 0; c < 3; c++)
            if (!std::isfinite(positions[i][c]) || !std::isfinite(velocities[i][c])) {
                std::ostringstream m;
                m << "SELMChannelIntegrator: the simulation became unstable at step " << stepCount_ << ": particle " << i << " has position ("
                  << positions[i][0] << ", " << positions[i][1] << ", " << positions[i][2] << ") nm and velocity (" << velocities[i][0] << ", "
                  << velocities[i][1] << ", " << velocities[i][2] << ") nm/ps. Check the forces and the step size.";
                throw OpenMMException(m.str());
            }
    if (!fluidStepRunning_)
        checkFluidFinite(stepCount_);
}

void ChannelDynamics::checkFluidFinite(std::uint64_t step) const {
    if (!std::isfinite(dot(fluid_, fluid_))) {
        std::ostringstream m;
        m << "SELMChannelIntegrator: the simulation became unstable at step " << step << ": the fluid velocity is not finite";
        throw OpenMMException(m.str());
    }
}

StepProfile ChannelDynamics::profile() const {
    finishFluidStep();
    StepProfile p = profile_;
    p.noise += backgroundProfile_.noise;
    p.fluid += backgroundProfile_.fluid;
    p.overlapped = backgroundProfile_.noise + backgroundProfile_.fluid;
    p.coupling = retiredCouplingSeconds_ + coupling_->seconds() + couplingPlus_->seconds() + couplingMinus_->seconds();
    return p;
}

void ChannelDynamics::step(std::vector<Vec3>& positions, std::vector<Vec3>& velocities, const std::vector<Vec3>& forces) {
    overlapTiming_.stepStarts();
    const Stopwatch watch(profile_.total);
    profile_.steps++;
    for (int i : coupled_)
        for (int c = 0; c < 3; c++)
            if (!std::isfinite(positions[i][c]) || !std::isfinite(velocities[i][c]))
                checkFinite(positions, velocities);
    averagedVelocities_.resize(positions.size());
    if (params_.fluidScheme == FluidSchemeType::SteadyStokes)
        stepOverdamped(positions, velocities, forces);
    else
        stepInertial(positions, velocities, forces);
    checkFinite(positions, velocities);
    for (int i : coupled_)
        checkInsideChannel(i, positions[i], "at the end of the step");
    stepCount_++;
    overlapTiming_.stepEnds();
}

void ChannelDynamics::fillNormals(std::uint64_t step, std::uint32_t stream, std::vector<double>& out, double& seconds) {
    const Stopwatch watch(seconds);
    // Counter-based: each thread fills its own range, and the numbers do not depend on the thread count.
    parallel_.forRange(out.size(), [&](std::size_t begin, std::size_t end, int) {
        random_.fillNormals(step, stream, begin, end - begin, out.data() + begin);
    });
}

const ForcingRequest* ChannelDynamics::requestThermalForcing(std::uint64_t step, std::uint32_t stream, double& seconds) {
    const double kT = params_.kT();
    if (kT == 0.0)
        return nullptr;
    fillNormals(step, stream, fluidNormals_, seconds);
    // Covariance 2 kT mu (-Lf) / (h^3 dt): the fluctuation-dissipation forcing of one step (Eq. 46).
    forcingRequest_ = ForcingRequest{forcing_.get(), fluidNormals_.data(),
                                     std::sqrt(2.0 * kT * params_.fluidViscosity / (grid_.cellVolume() * params_.timeStep))};
    return &forcingRequest_;
}

void ChannelDynamics::stepInertial(std::vector<Vec3>& positions, std::vector<Vec3>& velocities, const std::vector<Vec3>& forces) {
    const double dt = params_.timeStep, kT = params_.kT();
    const std::size_t n = coupled_.size();
    if (params_.exchangeScheme == ExchangeSchemeType::Explicit && !explicitLimitChecked_)
        checkExplicitExchangeLimit(positions);
    // B, then A to the midpoint.
    midpoints_.resize(n);
    coupledVelocities_.resize(n);
    for (std::size_t p = 0; p < n; p++) {
        const int i = coupled_[p];
        checkInsideChannel(i, positions[i], "at the start of the step");
        coupledVelocities_[p] = velocities[i] + forces[i] * (dt * inverseMass_[p]);
        averagedVelocities_[i] = coupledVelocities_[p] * 0.5;
        midpoints_[p] = positions[i] + coupledVelocities_[p] * (0.5 * dt);
        checkInsideChannel(i, midpoints_[p], "at the midpoint of the step");
    }
    coupling_->locate(midpoints_);
    // O: the exchange, then the fluid with its own forcing.
    ExchangeNoise noise;
    if (kT > 0.0) {
        fillNormals(stepCount_, ParticleImpulse, particleNormals_, profile_.noise);
        noise.particle = particleNormals_.data();
        if (params_.exchangeScheme == ExchangeSchemeType::BackwardEuler) {
            fillNormals(stepCount_, SlipParticle, slipNormals_, profile_.noise);
            fillNormals(stepCount_, SlipFluid, slipFluidNormals_, profile_.noise);
            noise.slipParticle = slipNormals_.data();
            noise.slipFluid = slipFluidNormals_.data();
        }
    }
    finishFluidStep();  // the previous step's fluid, overlapped with the forces and the work above
    {
        const Stopwatch exchangeWatch(profile_.exchange);
        exchange_->apply(inverseMass_, coupledVelocities_, fluid_, noise);
    }
    if (overlapFluidStep()) {
        fluidStepTask_.step = stepCount_;
        parallel_.startBackground(fluidStepTask_);
        fluidStepRunning_ = true;
    } else {
        // Timed in turn only (FluidOverlap::WhenItPays): overlapped, it runs narrower and beside the forces.
        const double before = profile_.noise + profile_.fluid;
        advanceFluid(stepCount_, profile_);
        overlapTiming_.fluidStepTook(profile_.noise + profile_.fluid - before);
    }
    // A to the end of the step.
    for (std::size_t p = 0; p < n; p++) {
        const int i = coupled_[p];
        velocities[i] = coupledVelocities_[p];
        averagedVelocities_[i] += coupledVelocities_[p] * 0.5;
        positions[i] = midpoints_[p] + coupledVelocities_[p] * (0.5 * dt);
    }
}

bool ChannelDynamics::overlapFluidStep() const {
    return fluidOverlap_ == FluidOverlap::Always || (fluidOverlap_ == FluidOverlap::WhenItPays && overlapTiming_.pays());
}

void ChannelDynamics::advanceFluid(std::uint64_t step, StepProfile& profile) {
    const ForcingRequest* forcing = requestThermalForcing(step, FluidForcing, profile.noise);
    const Stopwatch fluidWatch(profile.fluid);
    fluidScheme_->advance(fluid_, forcing);
}

/*
 * Quasi-steady (overdamped) Stokes: fluid inertia and particle inertia are neglected and the drag is
 * infinite (no slip, no excess mass), so the particles move with the interpolated steady Stokes flow
 *     dX = Gamma u dt,   -mu Lf u + G p = Lambda F + g,  D u = 0,
 * Euler-Maruyama in time. With g the same fluctuation-dissipation forcing as the inertial fluid
 * (covariance 2 kT mu (-Lf)/(h^3 dt)), Gamma u dt has covariance exactly 2 kT M dt with
 * M = Gamma (-mu P Lf P)^+ Lambda. Near a wall M depends on position, and Brownian dynamics needs the
 * thermal drift kT div M, which a plain Euler step misses. It is supplied by a random finite difference
 * (Delong et al. 2014): with W standard normal and a small delta,
 *     kT div M = E[(kT/delta) (Gamma(X + delta W/2) - Gamma(X - delta W/2)) S Lambda(X) W]
 *              + E[(kT/delta) Gamma(X) S (Lambda(X + delta W/2) - Lambda(X - delta W/2)) W],
 * the second term rides along in the main solve, so a step costs two steady solves. The step is first
 * order weak; the force is F(X^n) as OpenMM computes it. Velocities reported are (X^{n+1} - X^n)/dt.
 */
void ChannelDynamics::stepOverdamped(std::vector<Vec3>& positions, std::vector<Vec3>& velocities, const std::vector<Vec3>& forces) {
    finishFluidStep();
    const double dt = params_.timeStep, kT = params_.kT();
    const std::size_t n = coupled_.size();
    gatherCoupled(positions, forces, "at the start of the step");
    work_.setZero();
    coupling_->spread(coupledForces_, work_);
    const ForcingRequest* g = requestThermalForcing(stepCount_, FluidForcing, profile_.noise);
    const bool drift = params_.thermalDrift && kT > 0.0 && n > 0;
    const double delta = 1e-4 * grid_.h;
    if (drift) {
        fillNormals(stepCount_, DriftDirection, particleNormals_, profile_.noise);
        std::vector<Vec3>& direction = coupledForces_;  // reused for W (the forces are spread already)
        for (std::size_t p = 0; p < n; p++)
            direction[p] = Vec3(particleNormals_[3 * p], particleNormals_[3 * p + 1], particleNormals_[3 * p + 2]);
        shifted_.resize(n);
        for (std::size_t p = 0; p < n; p++)
            shifted_[p] = midpoints_[p] + direction[p] * (0.5 * delta);
        couplingPlus_->locate(shifted_);
        for (std::size_t p = 0; p < n; p++)
            shifted_[p] = midpoints_[p] - direction[p] * (0.5 * delta);
        couplingMinus_->locate(shifted_);
        for (std::size_t p = 0; p < n; p++)
            shifted_[p] = direction[p] * (kT / delta);
        couplingPlus_->spread(shifted_, work_);
        for (std::size_t p = 0; p < n; p++)
            shifted_[p] = -shifted_[p];
        couplingMinus_->spread(shifted_, work_);
    }
    solveSteadyWithForcing(g);
    coupling_->interpolate(fluid_, interpolated_);
    coupledVelocities_ = interpolated_;
    if (drift) {
        secondForcing_.setZero();
        coupling_->spread(coupledForces_, secondForcing_);
        steadySolver().solve(secondForcing_, secondForcing_);
        couplingPlus_->interpolate(secondForcing_, interpolated_);
        for (std::size_t p = 0; p < n; p++)
            coupledVelocities_[p] += interpolated_[p] * (kT / delta);
        couplingMinus_->interpolate(secondForcing_, interpolated_);
        for (std::size_t p = 0; p < n; p++)
            coupledVelocities_[p] -= interpolated_[p] * (kT / delta);
    }
    for (std::size_t p = 0; p < n; p++) {
        const int i = coupled_[p];
        velocities[i] = averagedVelocities_[i] = coupledVelocities_[p];
        positions[i] = midpoints_[p] + coupledVelocities_[p] * dt;
    }
}

void ChannelDynamics::gatherCoupled(const std::vector<Vec3>& positions, const std::vector<Vec3>& forces, const char* when) {
    const std::size_t n = coupled_.size();
    midpoints_.resize(n);
    coupledForces_.resize(n);
    for (std::size_t p = 0; p < n; p++) {
        const int i = coupled_[p];
        checkInsideChannel(i, positions[i], when);
        midpoints_[p] = positions[i];
        coupledForces_[p] = forces[i];
    }
    coupling_->locate(midpoints_);
}

void ChannelDynamics::solveSteadyWithForcing(const ForcingRequest* g) {
    ChannelStokesSolver& solver = steadySolver();
    if (g != nullptr && g->generator->generatesModes()) {
        // The forcing straight into the solver's mode buffers: no real-space field, no extra xy transforms.
        solver.toModes(work_);
        g->generator->addModes(g->normals, g->scale, solver.modes());
        solver.solveModesInto(fluid_);
        return;
    }
    if (g != nullptr) {
        g->generator->generate(g->normals, g->scale, thermalForcing_);
        addScaled(work_, 1.0, thermalForcing_);
    }
    solver.solve(work_, fluid_);
}

void ChannelDynamics::steadyVelocities(const std::vector<Vec3>& positions, const std::vector<Vec3>& forces, std::vector<Vec3>& velocities) {
    finishFluidStep();
    const std::size_t n = coupled_.size();
    gatherCoupled(positions, forces, "in the steady-velocity probe");
    secondForcing_.setZero();
    coupling_->spread(coupledForces_, secondForcing_);
    steadySolver().solve(secondForcing_, secondForcing_);
    coupling_->interpolate(secondForcing_, interpolated_);
    const double slip = (params_.fluidScheme == FluidSchemeType::SteadyStokes ? 0.0 : 1.0 / params_.drag);
    velocities.assign(positions.size(), Vec3());
    for (std::size_t p = 0; p < n; p++)
        velocities[coupled_[p]] = interpolated_[p] + coupledForces_[p] * slip;
}

void ChannelDynamics::setFluidVelocity(const FaceField& u) {
    finishFluidStep();
    for (int c = 0; c < 3; c++)
        if (u[c].size() != grid_.numComponent(c))
            throw OpenMMException("SELMChannelIntegrator: setFluidVelocity: component " + std::to_string(c) + " has " + std::to_string(u[c].size()) +
                                  " values, the grid needs " + std::to_string(grid_.numComponent(c)));
    fluid_ = u;
    projection_.project(fluid_);
}

void ChannelDynamics::sampleFluidEquilibrium() {
    finishFluidStep();
    const double kT = params_.kT();
    if (kT == 0.0) {
        fluid_.setZero();
        return;
    }
    random_.fillNormals(0, InitialFluid, slipFluidNormals_.size(), slipFluidNormals_.data());
    unpack(slipFluidNormals_.data(), fluid_);
    projection_.project(fluid_);
    const double amplitude = std::sqrt(kT / (params_.fluidDensity * grid_.cellVolume()));
    for (int c = 0; c < 3; c++)
        for (double& x : fluid_[c])
            x *= amplitude;
}

double ChannelDynamics::fluidKineticEnergy() const {
    finishFluidStep();
    return 0.5 * params_.fluidDensity * grid_.cellVolume() * dot(fluid_, fluid_);
}

double ChannelDynamics::particleKineticEnergy(const std::vector<Vec3>& velocities) const {
    double sum = 0.0;
    for (std::size_t p = 0; p < coupled_.size(); p++)
        sum += 0.5 * mass_[p] * velocities[coupled_[p]].dot(velocities[coupled_[p]]);
    return sum;
}

namespace {
const char CheckpointTag[8] = {'S', 'E', 'L', 'M', 'C', 'K', 'P', '1'};
template <class T>
void writeRaw(std::ostream& out, const T& x) {
    out.write(reinterpret_cast<const char*>(&x), sizeof(T));
}
template <class T>
void readRaw(std::istream& in, T& x) {
    in.read(reinterpret_cast<char*>(&x), sizeof(T));
}
} // namespace

void ChannelDynamics::adoptState(const FaceField& fluid, std::uint64_t stepCount) {
    finishFluidStep();
    for (int c = 0; c < 3; c++)
        if (fluid[c].size() != grid_.numComponent(c))
            throw OpenMMException("SELMChannelIntegrator: adoptState: component " + std::to_string(c) + " has " + std::to_string(fluid[c].size()) +
                                  " values, the grid needs " + std::to_string(grid_.numComponent(c)));
    fluid_ = fluid;
    stepCount_ = stepCount;
}

void ChannelDynamics::writeCheckpoint(std::ostream& out) const {
    finishFluidStep();
    out.write(CheckpointTag, sizeof(CheckpointTag));
    writeRaw(out, grid_.nx);
    writeRaw(out, grid_.ny);
    writeRaw(out, grid_.nz);
    writeRaw(out, grid_.h);
    writeRaw(out, random_.seed());
    writeRaw(out, stepCount_);
    for (int c = 0; c < 3; c++)
        out.write(reinterpret_cast<const char*>(fluid_[c].data()), sizeof(double) * fluid_[c].size());
}

void ChannelDynamics::readCheckpoint(std::istream& in) {
    finishFluidStep();
    char tag[sizeof(CheckpointTag)];
    in.read(tag, sizeof(tag));
    if (!in || std::memcmp(tag, CheckpointTag, sizeof(tag)) != 0)
        throw OpenMMException("SELMChannelIntegrator: the checkpoint does not hold SELM channel data");
    ChannelGrid g;
    readRaw(in, g.nx);
    readRaw(in, g.ny);
    readRaw(in, g.nz);
    readRaw(in, g.h);
    if (g != grid_)
        throw OpenMMException("SELMChannelIntegrator: the checkpoint was written for a different grid");
    std::uint64_t seed, steps;
    readRaw(in, seed);
    readRaw(in, steps);
    FaceField u(grid_);
    for (int c = 0; c < 3; c++)
        in.read(reinterpret_cast<char*>(u[c].data()), sizeof(double) * u[c].size());
    if (!in)
        throw OpenMMException("SELMChannelIntegrator: the checkpoint is truncated");
    random_.setSeed(seed);
    stepCount_ = steps;
    fluid_ = u;
}

} // namespace SELM
