#include "SELMChannelIntegrator.h"
#include "SELMChannelIntegratorProxy.h"
#include "openmm/serialization/SerializationProxy.h"

// Registered when the library is loaded, so XmlSerializer knows the integrator as soon as the plugin or
// the Python module is imported.
__attribute__((constructor)) static void registerSELMSerializationProxies() {
    OpenMM::SerializationProxy::registerProxy(typeid(SELM::SELMChannelIntegrator), new SELM::SELMChannelIntegratorProxy());
}
