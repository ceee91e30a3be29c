#include "SELMChannelIntegratorProxy.h"
#include "SELMChannelIntegrator.h"
#include "openmm/OpenMMException.h"
#include "openmm/serialization/SerializationNode.h"
#include <cctype>
#include <cerrno>
#include <cmath>
#include <climits>
#include <cstdlib>
#include <string>

using namespace SELM;
using OpenMM::SerializationNode;

namespace {
// 2: fluidStepOverlap and deterministicTransforms (version 1 is read with their defaults).
const int ProxyVersion = 2;

// SerializationNode's getDoubleProperty and getIntProperty read numbers leniently (atof: "abc" is 0, "1.5x" is 1.5), so
// a typing error would silently become another parameter (temperature 0, no force groups). The proxy reads each of
// its numbers as text and refuses what does not parse whole, or what is out of range.
[[noreturn]] void refuse(const std::string& name, const std::string& text, const std::string& what) {
    throw OpenMM::OpenMMException("SELMChannelIntegrator: the XML attribute " + name + "=\"" + text + "\" is not " + what);
}

double readDouble(const SerializationNode& node, const std::string& name) {
    const std::string& text = node.getStringProperty(name);
    const char* begin = text.c_str();
    char* end = nullptr;
    errno = 0;
    const double value = std::strtod(begin, &end);
    if (text.empty() || std::isspace((unsigned char) text[0]) || end != begin + text.size())
        refuse(name, text, "a number");
    if (errno == ERANGE && (value == HUGE_VAL || value == -HUGE_VAL))
        refuse(name, text, "a number in the range of a double");
    return value;
}

int readInt(const SerializationNode& node, const std::string& name) {
    const std::string& text = node.getStringProperty(name);
    const char* begin = text.c_str();
    char* end = nullptr;
    errno = 0;
    const long value = std::strtol(begin, &end, 10);
    if (text.empty() || std::isspace((unsigned char) text[0]) || end != begin + text.size())
        refuse(name, text, "an integer");
    if (errno == ERANGE || value < INT_MIN || value > INT_MAX)
        refuse(name, text, "an integer in the range of an int (" + std::to_string(INT_MIN) + " to " + std::to_string(INT_MAX) + ")");
    return (int) value;
}

// setBoolProperty writes "1" or "0"; "true" and "false" are read too, for hand-written files.
bool readBool(const SerializationNode& node, const std::string& name) {
    const std::string& text = node.getStringProperty(name);
    if (text == "1" || text == "true")
        return true;
    if (text == "0" || text == "false")
        return false;
    refuse(name, text, "a boolean (1, 0, true or false)");
}
} // namespace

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
    const int version = readInt(node, "version");
    if (version < 1 || version > ProxyVersion)
        throw OpenMM::OpenMMException("SELMChannelIntegrator: unsupported XML version " + std::to_string(version) + " (this build reads versions 1 to " +
                                      std::to_string(ProxyVersion) + ")");
    const std::vector<int> n = {readInt(node, "nx"), readInt(node, "ny"), readInt(node, "nz")};
    SELMChannelIntegrator* integrator =
        new SELMChannelIntegrator(readDouble(node, "stepSize"), readDouble(node, "temperature"), n, readDouble(node, "gridSpacing"),
                                  readDouble(node, "fluidDensity"), readDouble(node, "fluidViscosity"), readDouble(node, "drag"));
    try {
        integrator->setConstraintTolerance(readDouble(node, "constraintTolerance"));
        integrator->setIntegrationForceGroups(readInt(node, "integrationForceGroups"));
        integrator->setFluidScheme(node.getStringProperty("fluidScheme"));
        integrator->setExchangeScheme(node.getStringProperty("exchangeScheme"));
        integrator->setExchangeTolerance(readDouble(node, "exchangeTolerance"));
        integrator->setKernel(node.getStringProperty("kernel"));
        integrator->setThermalForcing(node.getStringProperty("thermalForcing"));
        integrator->setRandomNumberSeed(readInt(node, "randomSeed"));
        if (version >= 2) {
            integrator->setFluidStepOverlap(node.getStringProperty("fluidStepOverlap"));
            integrator->setDeterministicTransforms(readBool(node, "deterministicTransforms"));
        }
    } catch (...) {
        delete integrator;
        throw;
    }
    return integrator;
}
