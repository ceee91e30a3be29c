#include "SELMChannelIntegratorProxy.h"
#include "SELMChannelIntegrator.h"
#include "openmm/OpenMMException.h"
#include "openmm/serialization/SerializationNode.h"
#include <string>

using namespace SELM;
using OpenMM::SerializationNode;

namespace {
// 2: fluidStepOverlap and deterministicTransforms (version 1 is read with their defaults).
const int ProxyVersion = 2;
}

SELMChannelIntegratorProxy::SELMChannelIntegratorProxy() : SerializationProxy("SELMChannelIntegrator") {}

void SELMChannelIntegratorProxy::serialize(const void* object, SerializationNode& node) const {
    const SELMChannelIntegrator& integrator = *reinterpret_cast<const SELMChannelIntegrator*>(object);
    node.setIntProperty("version", ProxyVersion);
    node.setDoubleProperty("stepSize", integrator.getStepSize());
    node.setDoubleProperty("constraintTolerance", integrator.getConstraintTolerance());
    node.setIntProperty("integrationForceGroups", integrator.getIntegrationForceGroups());
    node.setDoubleProperty("temperature", integrator.getTemperature());
    const std::vector<int> n = integrator.getGridSize();
    node.setIntProperty("nx", n[0]);
    node.setIntProperty("ny", n[1]);
    node.setIntProperty("nz", n[2]);
    node.setDoubleProperty("gridSpacing", integrator.getGridSpacing());
    node.setDoubleProperty("fluidDensity", integrator.getFluidDensity());
    node.setDoubleProperty("fluidViscosity", integrator.getFluidViscosity());
    node.setDoubleProperty("drag", integrator.getDrag());
    node.setStringProperty("fluidScheme", integrator.getFluidScheme());
    node.setStringProperty("exchangeScheme", integrator.getExchangeScheme());
    node.setDoubleProperty("exchangeTolerance", integrator.getExchangeTolerance());
    node.setStringProperty("kernel", integrator.getKernel());
    node.setStringProperty("thermalForcing", integrator.getThermalForcing());
    node.setIntProperty("randomSeed", integrator.getRandomNumberSeed());
    node.setStringProperty("fluidStepOverlap", integrator.getFluidStepOverlap());
    node.setBoolProperty("deterministicTransforms", integrator.getDeterministicTransforms());
}

void* SELMChannelIntegratorProxy::deserialize(const SerializationNode& node) const {
    const int version = node.getIntProperty("version");
    if (version < 1 || version > ProxyVersion)
        throw OpenMM::OpenMMException("SELMChannelIntegrator: unsupported XML version " + std::to_string(version) + " (this build reads versions 1 to " +
                                      std::to_string(ProxyVersion) + ")");
    const std::vector<int> n = {node.getIntProperty("nx"), node.getIntProperty("ny"), node.getIntProperty("nz")};
    SELMChannelIntegrator* integrator =
        new SELMChannelIntegrator(node.getDoubleProperty("stepSize"), node.getDoubleProperty("temperature"), n, node.getDoubleProperty("gridSpacing"),
                                  node.getDoubleProperty("fluidDensity"), node.getDoubleProperty("fluidViscosity"), node.getDoubleProperty("drag"));
    try {
        integrator->setConstraintTolerance(node.getDoubleProperty("constraintTolerance"));
        integrator->setIntegrationForceGroups(node.getIntProperty("integrationForceGroups"));
        integrator->setFluidScheme(node.getStringProperty("fluidScheme"));
        integrator->setExchangeScheme(node.getStringProperty("exchangeScheme"));
        integrator->setExchangeTolerance(node.getDoubleProperty("exchangeTolerance"));
        integrator->setKernel(node.getStringProperty("kernel"));
        integrator->setThermalForcing(node.getStringProperty("thermalForcing"));
        integrator->setRandomNumberSeed(node.getIntProperty("randomSeed"));
        if (version >= 2) {
            integrator->setFluidStepOverlap(node.getStringProperty("fluidStepOverlap"));
            integrator->setDeterministicTransforms(node.getBoolProperty("deterministicTransforms"));
        }
    } catch (...) {
        delete integrator;
        throw;
    }
    return integrator;
}
