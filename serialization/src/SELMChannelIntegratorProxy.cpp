#include "SELMChannelIntegratorProxy.h"
#include "SELMChannelIntegrator.h"
#include "openmm/OpenMMException.h"
#include "openmm/serialization/SerializationNode.h"
#include <cctype>
#include <cerrno>
#include <climits>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <limits>
#include <sstream>
#include <string>

using namespace SELM;
using OpenMM::SerializationNode;

namespace {
// 2: fluidStepOverlap and deterministicTransforms; 3: the flow (fluidBodyForce, lower- and upperWallVelocity, x and y)
// and the particles' own drags (a child ParticleDrags of Particle nodes: index, drag). Older versions are read with the
// defaults of what they lack.
const int ProxyVersion = 3;

// The flow's vectors, each written as its x and y attributes (name + "X", name + "Y"; z is 0 by definition).
const char* const FlowVectors[] = {"fluidBodyForce", "lowerWallVelocity", "upperWallVelocity"};

// SerializationNode's getDoubleProperty and getIntProperty read numbers leniently (atof: "abc" is 0, "1.5x" is 1.5), so
// a typing error would silently become another parameter (temperature 0, no force groups). The proxy reads each of
// its numbers as text and refuses what does not parse whole, or what is out of range.
[[noreturn]] void refuse(const std::string& name, const std::string& text, const std::string& what) {
    throw OpenMM::OpenMMException("SELMChannelIntegrator: the XML attribute " + name + "=\"" + text + "\" is not " + what);
}

// The decimal form setDoubleProperty writes and a person types: an optional sign, digits with an optional point (at
// least one digit), an optional exponent. strtod alone also takes hexadecimal ("0x10" is 16), "inf" and "nan".
bool isDecimal(const std::string& text) {
    std::size_t i = 0, digits = 0;
    const auto digitsFrom = [&](std::size_t& count) {
        for (; i < text.size() && std::isdigit((unsigned char) text[i]); i++)
            count++;
    };
    if (i < text.size() && (text[i] == '+' || text[i] == '-'))
        i++;
    digitsFrom(digits);
    if (i < text.size() && text[i] == '.') {
        i++;
        digitsFrom(digits);
    }
    if (digits == 0)
        return false;
    if (i < text.size() && (text[i] == 'e' || text[i] == 'E')) {
        i++;
        if (i < text.size() && (text[i] == '+' || text[i] == '-'))
            i++;
        std::size_t exponentDigits = 0;
        digitsFrom(exponentDigits);
        if (exponentDigits == 0)
            return false;
    }
    return i == text.size();
}

double readDouble(const SerializationNode& node, const std::string& name) {
    const std::string& text = node.getStringProperty(name);
    if (!isDecimal(text))
        refuse(name, text, "a decimal number (an optional sign, digits with an optional point, an optional exponent: 300, -0.5, 3e2)");
    const double value = std::strtod(text.c_str(), nullptr);
    // strtod reads 1e-400 as 0 and 1e-310 as a subnormal, which then passes for a small parameter (a temperature of
    // 0 K); both are refused with the overflows. A zero is zero only if its digits are.
    const std::size_t mantissaEnd = text.find_first_of("eE");
    const bool zeroDigits = text.substr(0, mantissaEnd).find_first_of("123456789") == std::string::npos;
    if (std::isinf(value) || (value == 0.0 ? !zeroDigits : !std::isnormal(value))) {
        std::ostringstream range;
        range << std::setprecision(17) << "a number in the range of a double (0, or a magnitude from " << std::numeric_limits<double>::min() << " to "
              << std::numeric_limits<double>::max() << ")";
        refuse(name, text, range.str());
    }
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
    OpenMM::Vec3 vectors[3];
    vectors[0] = integrator.getFluidBodyForce();
    integrator.getWallVelocities(vectors[1], vectors[2]);
    for (int v = 0; v < 3; v++) {
        node.setDoubleProperty(std::string(FlowVectors[v]) + "X", vectors[v][0]);
        node.setDoubleProperty(std::string(FlowVectors[v]) + "Y", vectors[v][1]);
    }
    SerializationNode& drags = node.createChildNode("ParticleDrags");
    for (const auto& d : integrator.getParticleDrags())
        drags.createChildNode("Particle").setIntProperty("index", d.first).setDoubleProperty("drag", d.second);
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
        if (version >= 3) {
            OpenMM::Vec3 vectors[3];
            for (int v = 0; v < 3; v++)
                vectors[v] = OpenMM::Vec3(readDouble(node, std::string(FlowVectors[v]) + "X"), readDouble(node, std::string(FlowVectors[v]) + "Y"), 0.0);
            integrator->setFluidBodyForce(vectors[0]);
            integrator->setWallVelocities(vectors[1], vectors[2]);
            for (const SerializationNode& child : node.getChildren())
                if (child.getName() == "ParticleDrags")
                    for (const SerializationNode& particle : child.getChildren())
                        integrator->setParticleDrag(readInt(particle, "index"), readDouble(particle, "drag"));
        }
    } catch (...) {
        delete integrator;
        throw;
    }
    return integrator;
}
