#include "selm/StepBackend.h"

namespace SELM {

const char* describe(StepPoint point) {
    switch (point) {
    case StepPoint::BeforeFirstStep:
        return "before the first step";
    case StepPoint::Start:
        return "at the start of the step";
    case StepPoint::Midpoint:
        return "at the midpoint of the step";
    case StepPoint::End:
        return "at the end of the step";
    case StepPoint::Probe:
        return "in the steady-velocity probe";
    }
    return "";
}

} // namespace SELM
