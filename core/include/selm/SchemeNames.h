#ifndef SELM_SCHEME_NAMES_H_
#define SELM_SCHEME_NAMES_H_

#include "selm/ChannelParameters.h"
#include "selm/Error.h"
#include "selm/Execution.h"
#include <string>
#include <utility>
#include <vector>

namespace SELM {

/** One option of a setting: its value, its name in the API and what it is, in one line. */
template <class Type>
struct SchemeName {
    Type value;
    const char* name;
    const char* description;
};

/**
 * The options of one setting (the fluid scheme, the exchange, ...), listed once: parsing, printing, the lists in
 * error messages and the Python package's tables all read them from here.
 */
template <class Type>
class SchemeTable {
public:
    SchemeTable(const char* setting, const char* plural, std::vector<SchemeName<Type>> options)
        : setting_(setting), plural_(plural), options_(std::move(options)) {}
    /** The setting's name in the API ("fluidScheme"). */
    const char* setting() const { return setting_; }
    const std::vector<SchemeName<Type>>& options() const { return options_; }
    std::string name(Type value) const {
        for (const SchemeName<Type>& o : options_)
            if (o.value == value)
                return o.name;
        throw Error(std::string(setting_) + " has no name for value " + std::to_string((int) value));
    }
    /** The value of a name; throws Error naming the setting, the name and every valid name. */
    Type parse(const std::string& name) const {
        for (const SchemeName<Type>& o : options_)
            if (name == o.name)
                return o.value;
        throw Error(std::string(setting_) + " = '" + name + "' is unknown; " + plural_ + " are " + quotedNames());
    }
    std::vector<std::string> names() const {
        std::vector<std::string> all;
        for (const SchemeName<Type>& o : options_)
            all.push_back(o.name);
        return all;
    }
    /** 'a', 'b', 'c' */
    std::string quotedNames() const {
        std::string s;
        for (std::size_t i = 0; i < options_.size(); i++)
            s += std::string(i ? ", '" : "'") + options_[i].name + "'";
        return s;
    }

private:
    const char* setting_;
    const char* plural_;
    std::vector<SchemeName<Type>> options_;
};

const SchemeTable<FluidSchemeType>& fluidSchemes();
const SchemeTable<ExchangeSchemeType>& exchangeSchemes();
const SchemeTable<PeskinKernel::Type>& kernels();
const SchemeTable<ThermalForcingType>& thermalForcings();
const SchemeTable<FluidOverlap>& fluidStepOverlaps();

/**
 * (name, description) of every option of the setting called so in the API: "fluidScheme", "exchangeScheme",
 * "kernel", "thermalForcing" or "fluidStepOverlap"; throws Error for another setting.
 */
std::vector<std::pair<std::string, std::string>> schemeOptions(const std::string& setting);

} // namespace SELM

#endif
