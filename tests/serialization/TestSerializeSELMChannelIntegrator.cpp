// XmlSerializer round trip of the integrator: every parameter survives, and the object is a SELMChannelIntegrator.
#include "SELMChannelIntegrator.h"
#include "openmm/serialization/XmlSerializer.h"
#include <gtest/gtest.h>
#include <sstream>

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
    std::stringstream xml;
    OpenMM::XmlSerializer::serialize<OpenMM::Integrator>(&integrator, "Integrator", xml);
    OpenMM::Integrator* copy = OpenMM::XmlSerializer::deserialize<OpenMM::Integrator>(xml);
    SELMChannelIntegrator* c = dynamic_cast<SELMChannelIntegrator*>(copy);
    ASSERT_NE(c, nullptr);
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
    const std::size_t version = text.find("version=\"2\"");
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
