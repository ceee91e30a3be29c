#ifndef OPENMM_SELM_CHANNEL_INTEGRATOR_PROXY_H_
#define OPENMM_SELM_CHANNEL_INTEGRATOR_PROXY_H_

#include "openmm/serialization/SerializationProxy.h"

namespace SELM {

/** XML form of SELMChannelIntegrator (every parameter; the fluid state belongs to checkpoints). */
class SELMChannelIntegratorProxy : public OpenMM::SerializationProxy {
public:
    SELMChannelIntegratorProxy();
    void serialize(const void* object, OpenMM::SerializationNode& node) const override;
    void* deserialize(const OpenMM::SerializationNode& node) const override;
};

} // namespace SELM

#endif
