// XmlSerializer round trip of the integrator: every parameter survives, and the object is a SELMChannelIntegrator.
#include "SELMChannelIntegrator.h"
#include "openmm/serialization/XmlSerializer.h"
#include <cstdlib>
#include <gtest/gtest.h>
#include <cstring>
#include <sstream>
#include <tuple>

using namespace SELM;

TEST(SerializeSELMChannelIntegrator, RoundTripKeepsEveryParameter) {
    SELMChannelIntegrator integrator(0.035, 310.0, {12, 10, 7}, 0.9, 700.0, 650.0, 5.676e4);
    integrator.setFluidScheme("euler-maruyama");
    integrator.setExchangeScheme("explicit");
    integrator.setExchangeTolerance(1e-10);
    integrator.setKernel("peskin3");
    integrator.setThermalForcing("stochastic-stress");
    integrator.setRandomNumberSeed(1234);
    integrator.setIntegrationForceGroups(5);
    integrator.setFluidStepOverlap("never");
    integrator.setDeterministicTransforms(true);
    integrator.setParticleDrag(7, 1.0 / 3.0);
    integrator.setParticleDrag(0, 5.676e10);
    integrator.setFluidBodyForce(OpenMM::Vec3(1.25, -3e-7, 0.0));
    integrator.setWallVelocities(OpenMM::Vec3(0.1, 0.2, 0.0), OpenMM::Vec3(-1.0 / 3.0, 0.0, 0.0));
    std::stringstream xml;
    OpenMM::XmlSerializer::serialize<OpenMM::Integrator>(&integrator, "Integrator", xml);
    OpenMM::Integrator* copy = OpenMM::XmlSerializer::deserialize<OpenMM::Integrator>(xml);
    SELMChannelIntegrator* c = dynamic_cast<SELMChannelIntegrator*>(copy);
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(c->getParticleDrags(), integrator.getParticleDrags());
    EXPECT_EQ(c->getParticleDrag(7), 1.0 / 3.0);
    EXPECT_EQ(c->getParticleDrag(3), 5.676e4);
    EXPECT_EQ(c->getStepSize(), 0.035);
    EXPECT_EQ(c->getTemperature(), 310.0);
    EXPECT_EQ(c->getGridSize(), (std::vector<int>{12, 10, 7}));
    EXPECT_EQ(c->getGridSpacing(), 0.9);
    EXPECT_EQ(c->getFluidDensity(), 700.0);
    EXPECT_EQ(c->getFluidViscosity(), 650.0);
    EXPECT_EQ(c->getDrag(), 5.676e4);
    EXPECT_EQ(c->getFluidScheme(), "euler-maruyama");
    EXPECT_EQ(c->getExchangeScheme(), "explicit");
    EXPECT_EQ(c->getExchangeTolerance(), 1e-10);
    EXPECT_EQ(c->getKernel(), "peskin3");
    EXPECT_EQ(c->getThermalForcing(), "stochastic-stress");
    EXPECT_EQ(c->getRandomNumberSeed(), 1234);
    EXPECT_EQ(c->getIntegrationForceGroups(), 5);
    EXPECT_EQ(c->getFluidStepOverlap(), "never");
    EXPECT_TRUE(c->getDeterministicTransforms());
    OpenMM::Vec3 lower, upper;
    c->getWallVelocities(lower, upper);
    EXPECT_EQ(c->getFluidBodyForce(), OpenMM::Vec3(1.25, -3e-7, 0.0));
    EXPECT_EQ(lower, OpenMM::Vec3(0.1, 0.2, 0.0));
    EXPECT_EQ(upper, OpenMM::Vec3(-1.0 / 3.0, 0.0, 0.0));
    delete copy;
}

TEST(SerializeSELMChannelIntegrator, VersionOneReadsWithTheDefaultsOfLaterSettings) {
    // Version 1 had neither fluidStepOverlap nor deterministicTransforms.
    SELMChannelIntegrator integrator(0.035, 310.0, {12, 10, 7}, 0.9, 700.0, 650.0, 5.676e4);
    integrator.setKernel("peskin6");
    std::stringstream xml;
    OpenMM::XmlSerializer::serialize<OpenMM::Integrator>(&integrator, "Integrator", xml);
    std::string text = xml.str();
    for (const std::string& attribute : {std::string(" fluidStepOverlap=\"auto\""), std::string(" deterministicTransforms=\"0\"")}) {
        const std::size_t at = text.find(attribute);
        ASSERT_NE(at, std::string::npos) << attribute << " in " << text;
        text.erase(at, attribute.size());
    }
    const std::size_t version = text.find("version=\"3\"");
    ASSERT_NE(version, std::string::npos);
    text.replace(version, 11, "version=\"1\"");
    std::stringstream old(text);
    OpenMM::Integrator* copy = OpenMM::XmlSerializer::deserialize<OpenMM::Integrator>(old);
    SELMChannelIntegrator* c = dynamic_cast<SELMChannelIntegrator*>(copy);
    ASSERT_NE(c, nullptr);
    EXPECT_EQ(c->getKernel(), "peskin6");
    EXPECT_EQ(c->getFluidStepOverlap(), "auto");
    EXPECT_FALSE(c->getDeterministicTransforms());
    delete copy;
}

TEST(SerializeSELMChannelIntegrator, VersionTwoReadsWithNoParticleDragsAndABadDragIsRefused) {
    SELMChannelIntegrator integrator(0.035, 310.0, {12, 10, 7}, 0.9, 700.0, 650.0, 5.676e4);
    integrator.setParticleDrag(2, 1e3);
    std::stringstream xml;
    OpenMM::XmlSerializer::serialize<OpenMM::Integrator>(&integrator, "Integrator", xml);
    const std::string text = xml.str();
    ASSERT_NE(text.find("<Particle drag=\"1000\" index=\"2\""), std::string::npos) << text;
    // Version 2 had no particle drags: a version 2 file (with no such child) reads with none set.
    std::string old = text;
    const std::size_t open = old.find("<ParticleDrags>"), close = old.find("</ParticleDrags>");
    ASSERT_NE(open, std::string::npos);
    old.erase(open, close + std::strlen("</ParticleDrags>") - open);
    old.replace(old.find("version=\"3\""), 11, "version=\"2\"");
    std::stringstream in(old);
    OpenMM::Integrator* copy = OpenMM::XmlSerializer::deserialize<OpenMM::Integrator>(in);
    EXPECT_TRUE(dynamic_cast<SELMChannelIntegrator&>(*copy).getParticleDrags().empty());
    delete copy;
    // A drag or an index that the setter refuses is refused, naming it.
    for (const auto& [from, to, fragment] : std::vector<std::tuple<std::string, std::string, std::string>>{
             {"drag=\"1000\"", "drag=\"-1\"", "particleDrag(2) = -1 Da/ps is not allowed"},
             {"drag=\"1000\"", "drag=\"1e3x\"", "attribute drag=\"1e3x\" is not a decimal number"},
             {"index=\"2\"", "index=\"-4\"", "particle index -4 is out of range"}}) {
        std::string bad = text;
        bad.replace(bad.find(from), from.size(), to);
        std::stringstream badIn(bad);
        try {
            delete OpenMM::XmlSerializer::deserialize<OpenMM::Integrator>(badIn);
            ADD_FAILURE() << to << " was read";
        } catch (const std::exception& e) {
            EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
        }
    }
}

namespace {
// The XML of a valid integrator with one attribute's value replaced (or, with a null value, the attribute removed).
std::string xmlWith(const std::string& name, const char* value) {
    SELMChannelIntegrator integrator(0.035, 310.0, {12, 10, 7}, 0.9, 700.0, 650.0, 5.676e4);
    std::stringstream out;
    OpenMM::XmlSerializer::serialize<OpenMM::Integrator>(&integrator, "Integrator", out);
    std::string xml = out.str();
    const std::size_t at = xml.find(" " + name + "=\"", xml.find("<Integrator"));
    EXPECT_NE(at, std::string::npos) << name;
    const std::size_t open = at + name.size() + 3, close = xml.find('"', open);
    if (value == nullptr)
        xml.erase(at, close + 1 - at);
    else
        xml.replace(open, close - open, value);
    return xml;
}

// The message of the exception that deserializing throws ("" when it deserializes).
std::string deserializeError(const std::string& xml) {
    std::stringstream in(xml);
    try {
        delete OpenMM::XmlSerializer::deserialize<OpenMM::Integrator>(in);
    } catch (const std::exception& e) {
        return e.what();
    }
    return "";
}
} // namespace

TEST(SerializeSELMChannelIntegrator, ANumberThatDoesNotParseWholeIsRefusedNamingTheAttributeAndTheText) {
    const std::vector<std::pair<std::string, const char*>> bad = {
        {"temperature", "abc"},       {"integrationForceGroups", "abc"}, {"stepSize", "1.5x"},   {"drag", ""},
        {"gridSpacing", " 1"},        {"fluidDensity", "7e2 "},          {"nx", "12.5"},         {"ny", "0x10"},
        {"nz", "99999999999"},        {"randomSeed", "3000000000"},      {"temperature", "1e999"}, {"exchangeTolerance", "1e-6,"},
        {"fluidViscosity", "--650"},  {"constraintTolerance", "1e-5e"},  {"version", "1a"},      {"fluidBodyForceX", "1,5"},
        {"upperWallVelocityY", "nan"}};
    for (const auto& [name, text] : bad) {
        const std::string message = deserializeError(xmlWith(name, text));
        EXPECT_NE(message.find("attribute " + name + "=\"" + text + "\" is not "), std::string::npos) << name << "=\"" << text << "\": " << message;
    }
}

TEST(SerializeSELMChannelIntegrator, ADeletedAttributeIsRefused) {
    for (const char* name : {"temperature", "nx", "drag", "integrationForceGroups", "kernel", "lowerWallVelocityX"})
        EXPECT_NE(deserializeError(xmlWith(name, nullptr)), "") << name;
}

TEST(SerializeSELMChannelIntegrator, NumbersInEveryWrittenFormAreRead) {
    for (const char* text : {"300", "3e2", "300.0", "+300", "3.0E+02"})
        EXPECT_EQ(deserializeError(xmlWith("temperature", text)), "") << text;
    EXPECT_EQ(deserializeError(xmlWith("randomSeed", "-2147483648")), "");
    EXPECT_EQ(deserializeError(xmlWith("integrationForceGroups", "-1")), "");
    std::stringstream in(xmlWith("temperature", "2.5e2"));
    OpenMM::Integrator* copy = OpenMM::XmlSerializer::deserialize<OpenMM::Integrator>(in);
    EXPECT_EQ(dynamic_cast<SELMChannelIntegrator&>(*copy).getTemperature(), 250.0);
    delete copy;
}

TEST(SerializeSELMChannelIntegrator, HexadecimalInfinityAndNanAreNotDecimalNumbers) {
    // strtod reads each of these (0x10 as 16 K); setDoubleProperty never writes them.
    for (const char* text : {"0x10", "0X1p4", "-0x1", "inf", "-inf", "Infinity", "nan", "NaN", "nan(1)", ".", "+", "1e+", ".e1", "1.2.3"}) {
        const std::string message = deserializeError(xmlWith("temperature", text));
        EXPECT_NE(message.find("attribute temperature=\"" + std::string(text) + "\" is not a decimal number (an optional sign, digits with an optional point, an optional exponent"),
                  std::string::npos)
            << text << ": " << message;
    }
}

TEST(SerializeSELMChannelIntegrator, NumbersThatUnderflowOrAreSubnormalAreOutOfRange) {
    // strtod reads 1e-400 as 0 (a temperature of 0 K) and 1e-310 as a subnormal double.
    const std::string range = "is not a number in the range of a double (0, or a magnitude from 2.2250738585072014e-308 to 1.7976931348623157e+308)";
    for (const auto& [name, text] :
         std::vector<std::pair<std::string, std::string>>{{"temperature", "1e-400"}, {"temperature", "4.9e-324"}, {"temperature", "-1e-310"},
                                                          {"drag", "2.2250738585072009e-308"}, {"stepSize", "0.0000001e-320"}, {"fluidDensity", "1e309"},
                                                          {"exchangeTolerance", "-1e999"}}) {
        const std::string message = deserializeError(xmlWith(name, text.c_str()));
        EXPECT_NE(message.find("attribute " + name + "=\"" + text + "\" " + range), std::string::npos) << name << "=\"" << text << "\": " << message;
    }
    // Zero in any form, the smallest normal double and numbers of either form of point are read.
    for (const char* text : {"0", "-0", "0.0", "0e-400", "000.000E+999", "2.2250738585072014e-308", ".5", "5.", "1.7976931348623157e308"}) {
        std::stringstream in(xmlWith("temperature", text));
        OpenMM::Integrator* copy = nullptr;
        EXPECT_NO_THROW(copy = OpenMM::XmlSerializer::deserialize<OpenMM::Integrator>(in)) << text;
        if (copy != nullptr) {
            EXPECT_EQ(dynamic_cast<SELMChannelIntegrator&>(*copy).getTemperature(), std::strtod(text, nullptr)) << text;
        }
        delete copy;
    }
}
