// Python bindings of SELMChannelIntegrator (module openmmselm.selm; users import openmmselm).
%module(package="openmmselm") selm

%include "std_string.i"
%include "std_vector.i"
%include "std_map.i"
namespace std {
%template(vectori) vector<int>;
%template(vectors) vector<string>;
%template(vectord) vector<double>;
%template(mapsd) map<string, double>;
}

%import "openmm_stub.i"

%{
#include "SELMChannelIntegrator.h"
#include "openmm/OpenMMException.h"
#include <cstring>

// OpenMMException becomes openmmselm.SELMError, a subclass of both openmm.OpenMMException and ValueError.
static void raiseSELMError(const char* message) {
    PyObject* module = PyImport_ImportModule("openmmselm._errors");
    PyObject* type = (module != nullptr ? PyObject_GetAttrString(module, "SELMError") : nullptr);
    if (type != nullptr) {
        PyErr_SetString(type, message);
        Py_DECREF(type);
    } else {
        PyErr_Clear();
        PyErr_SetString(PyExc_ValueError, message);
    }
    Py_XDECREF(module);
}
%}

// Steps run without the GIL, as OpenMM's own Integrator.step: Python threads beside a run (a sweep's heartbeat, a
// progress reporter) go on while it steps.
%exception SELM::SELMChannelIntegrator::step {
    std::string selmError;
    bool openmmError = false, failed = false;
    Py_BEGIN_ALLOW_THREADS
    try {
        $action
    } catch (const OpenMM::OpenMMException& e) {
        failed = openmmError = true;
        selmError = e.what();
    } catch (const std::exception& e) {
        failed = true;
        selmError = e.what();
    }
    Py_END_ALLOW_THREADS
    if (failed) {
        if (openmmError)
            raiseSELMError(selmError.c_str());
        else
            PyErr_SetString(PyExc_RuntimeError, selmError.c_str());
        SWIG_fail;
    }
}

%exception {
    try {
        $action
    } catch (const OpenMM::OpenMMException& e) {
        raiseSELMError(e.what());
        SWIG_fail;
    } catch (const std::exception& e) {
        PyErr_SetString(PyExc_RuntimeError, e.what());
        SWIG_fail;
    }
}

%pythoncode %{
import openmm.unit as _unit

def _inUnit(value, u):
    """A plain number in OpenMM units from a Quantity or a number."""
    if _unit.is_quantity(value):
        return value.value_in_unit(u)
    return value

def _gridSize(gridSize):
    """(Nx, Ny, Nz) as ints: an entry that is not a whole number (4.5, NaN) or beyond a C int is refused, not truncated."""
    import math, numbers
    from ._errors import SELMError
    def refuse(why):
        raise SELMError('SELMChannelIntegrator: gridSize = %r is not allowed; %s' % (gridSize, why))
    try:
        values = tuple(gridSize)
    except TypeError:
        refuse('it must be three whole numbers (Nx, Ny, Nz)')
    out = []
    for n in values:
        if isinstance(n, bool) or not isinstance(n, numbers.Real):
            refuse('its entries must be whole numbers, got %r' % (n,))
        if not isinstance(n, numbers.Integral) and not (math.isfinite(n) and float(n).is_integer()):
            refuse('its entries must be whole numbers (cells), got %r' % (n,))
        if not -2**31 <= int(n) < 2**31:
            refuse('its entries must be below 2^31, got %r' % (n,))
        out.append(int(n))
    return tuple(out)

def _realArray(a, what):
    """a as a float64 numpy array; a complex one is refused instead of losing its imaginary part."""
    import numpy
    a = numpy.asarray(a)
    if numpy.iscomplexobj(a):
        from ._errors import SELMError
        raise SELMError('SELMChannelIntegrator.%s: the array has complex dtype %s; it must be real (float64)' % (what, a.dtype))
    return numpy.ascontiguousarray(a, dtype=numpy.float64)

_picosecond = _unit.picosecond
_kelvin = _unit.kelvin
_nanometer = _unit.nanometer
_density = _unit.dalton / _unit.nanometer**3
_viscosity = _unit.dalton / (_unit.nanometer * _unit.picosecond)
_drag = _unit.dalton / _unit.picosecond
_forcePerVolume = _unit.kilojoule_per_mole / _unit.nanometer**4
_velocity = _unit.nanometer / _unit.picosecond

def _particleIndex(index, method):
    """A particle's index as an int: a value that is not a whole number (1.5, True) is refused, not truncated."""
    import numbers
    if isinstance(index, bool) or not isinstance(index, numbers.Integral) or not -2**31 <= int(index) < 2**31:
        from ._errors import SELMError
        raise SELMError('SELMChannelIntegrator.%s: index = %r is not allowed; it must be a whole number (a particle\'s index '
                        'in the System)' % (method, index))
    return int(index)

def _vector3(value, u, what):
    """A 3-vector (Vec3, sequence, numpy array or a Quantity of one) as three floats in OpenMM units."""
    import numpy
    from ._errors import SELMError
    value = _inUnit(value, u)
    a = numpy.asarray(value)
    if numpy.iscomplexobj(a) or a.shape != (3,) or not numpy.issubdtype(a.dtype, numpy.number):
        raise SELMError('SELMChannelIntegrator.%s: %r is not a 3-vector of real numbers (x, y, z)' % (what, value))
    return tuple(float(x) for x in a)
%}

%pythonprepend SELM::SELMChannelIntegrator::SELMChannelIntegrator %{
    stepSize = _inUnit(stepSize, _picosecond)
    temperature = _inUnit(temperature, _kelvin)
    gridSize = _gridSize(gridSize)
    gridSpacing = _inUnit(gridSpacing, _nanometer)
    fluidDensity = _inUnit(fluidDensity, _density)
    fluidViscosity = _inUnit(fluidViscosity, _viscosity)
    drag = _inUnit(drag, _drag)
%}
%pythonprepend SELM::SELMChannelIntegrator::setStepSize %{
    size = _inUnit(size, _picosecond)
%}
%pythonprepend SELM::SELMChannelIntegrator::setTemperature %{
    temperature = _inUnit(temperature, _kelvin)
%}
%pythonprepend SELM::SELMChannelIntegrator::setGridSize %{
    gridSize = _gridSize(gridSize)
%}
%pythonprepend SELM::SELMChannelIntegrator::setGridSpacing %{
    spacing = _inUnit(spacing, _nanometer)
%}
%pythonprepend SELM::SELMChannelIntegrator::setFluidDensity %{
    density = _inUnit(density, _density)
%}
%pythonprepend SELM::SELMChannelIntegrator::setFluidViscosity %{
    viscosity = _inUnit(viscosity, _viscosity)
%}
%pythonprepend SELM::SELMChannelIntegrator::setDrag %{
    drag = _inUnit(drag, _drag)
%}
%pythonappend SELM::SELMChannelIntegrator::getTemperature %{
    val = _unit.Quantity(val, _kelvin)
%}
%pythonappend SELM::SELMChannelIntegrator::getGridSpacing %{
    val = _unit.Quantity(val, _nanometer)
%}
%pythonappend SELM::SELMChannelIntegrator::getFluidDensity %{
    val = _unit.Quantity(val, _density)
%}
%pythonappend SELM::SELMChannelIntegrator::getFluidViscosity %{
    val = _unit.Quantity(val, _viscosity)
%}
%pythonappend SELM::SELMChannelIntegrator::getDrag %{
    val = _unit.Quantity(val, _drag)
%}
%pythonprepend SELM::SELMChannelIntegrator::setParticleDrag %{
    index = _particleIndex(index, 'setParticleDrag')
    drag = _inUnit(drag, _drag)
%}
%pythonprepend SELM::SELMChannelIntegrator::getParticleDrag %{
    index = _particleIndex(index, 'getParticleDrag')
%}
%pythonappend SELM::SELMChannelIntegrator::getParticleDrag %{
    val = _unit.Quantity(val, _drag)
%}
%pythonappend SELM::SELMChannelIntegrator::getStepProfile %{
    val = dict(val)
%}
%pythonappend SELM::SELMChannelIntegrator::getFluidKineticEnergy %{
    val = _unit.Quantity(val, _unit.kilojoule_per_mole)
%}

namespace SELM {

class SELMChannelIntegrator : public OpenMM::Integrator {
public:
    SELMChannelIntegrator(double stepSize, double temperature, const std::vector<int>& gridSize, double gridSpacing, double fluidDensity,
                          double fluidViscosity, double drag);
    virtual void setStepSize(double size);
    double getTemperature() const;
    void setTemperature(double temperature);
    std::vector<int> getGridSize() const;
    void setGridSize(const std::vector<int>& gridSize);
    double getGridSpacing() const;
    void setGridSpacing(double spacing);
    double getFluidDensity() const;
    void setFluidDensity(double density);
    double getFluidViscosity() const;
    void setFluidViscosity(double viscosity);
    double getDrag() const;
    void setDrag(double drag);
    void setParticleDrag(int index, double drag);
    double getParticleDrag(int index) const;
    const std::string& getFluidScheme() const;
    void setFluidScheme(const std::string& scheme);
    const std::string& getExchangeScheme() const;
    void setExchangeScheme(const std::string& scheme);
    const std::string& getKernel() const;
    void setKernel(const std::string& kernel);
    const std::string& getThermalForcing() const;
    void setThermalForcing(const std::string& generator);
    double getExchangeTolerance() const;
    void setExchangeTolerance(double tolerance);
    const std::string& getFluidStepOverlap() const;
    void setFluidStepOverlap(const std::string& overlap);
    bool getDeterministicTransforms() const;
    void setDeterministicTransforms(bool deterministic);
    static std::vector<std::string> getSchemeNames(const std::string& setting);
    static std::string getSchemeDescription(const std::string& setting, const std::string& name);
    int getRandomNumberSeed() const;
    void setRandomNumberSeed(int seed);
    virtual void step(int steps);
    double getFluidKineticEnergy() const;
    long long getFluidDegreesOfFreedom() const;
    int getLastExchangeIterations() const;
    std::map<std::string, double> getStepProfile() const;
};

}

%extend SELM::SELMChannelIntegrator {
    /** The C++ object behind a plain openmm.Integrator proxy, or None (used by deserialization and copies). */
    static SELM::SELMChannelIntegrator* _cast(OpenMM::Integrator* integrator) {
        return dynamic_cast<SELM::SELMChannelIntegrator*>(integrator);
    }

    /** u, v, w as raw bytes of doubles (one copy; numpy views them without parsing). */
    PyObject* _fluidVelocityBytes() const {
        std::vector<double> u, v, w;
        $self->getFluidVelocity(u, v, w);
        PyObject* parts = PyTuple_New(3);
        const std::vector<double>* all[3] = {&u, &v, &w};
        for (int c = 0; c < 3; c++)
            PyTuple_SET_ITEM(parts, c, PyBytes_FromStringAndSize(reinterpret_cast<const char*>(all[c]->data()), sizeof(double) * all[c]->size()));
        return parts;
    }

    std::vector<double> _stepAveragedVelocities() const {
        std::vector<OpenMM::Vec3> v;
        $self->getStepAveragedVelocities(v);
        std::vector<double> out(3 * v.size());
        for (std::size_t i = 0; i < v.size(); i++)
            for (int c = 0; c < 3; c++)
                out[3 * i + c] = v[i][c];
        return out;
    }

    void _setFluidBodyForce(double x, double y, double z) { $self->setFluidBodyForce(OpenMM::Vec3(x, y, z)); }
    std::vector<double> _fluidBodyForce() const {
        const OpenMM::Vec3 f = $self->getFluidBodyForce();
        return {f[0], f[1], f[2]};
    }
    void _setWallVelocities(double lx, double ly, double lz, double ux, double uy, double uz) {
        $self->setWallVelocities(OpenMM::Vec3(lx, ly, lz), OpenMM::Vec3(ux, uy, uz));
    }
    std::vector<double> _wallVelocities() const {
        OpenMM::Vec3 lower, upper;
        $self->getWallVelocities(lower, upper);
        return {lower[0], lower[1], lower[2], upper[0], upper[1], upper[2]};
    }
    std::vector<double> _wallShearStress() const {
        OpenMM::Vec3 lower, upper;
        $self->getWallShearStress(lower, upper);
        return {lower[0], lower[1], lower[2], upper[0], upper[1], upper[2]};
    }

    /** Flat (x, y, z per particle) forces in kJ/mol/nm -> flat steady velocities in nm/ps. */
    std::vector<double> _steadyVelocities(const std::vector<double>& forces) const {
        std::vector<OpenMM::Vec3> f(forces.size() / 3), v;
        for (std::size_t i = 0; i < f.size(); i++)
            f[i] = OpenMM::Vec3(forces[3 * i], forces[3 * i + 1], forces[3 * i + 2]);
        $self->computeSteadyVelocities(f, v);
        std::vector<double> out(3 * v.size());
        for (std::size_t i = 0; i < v.size(); i++)
            for (int c = 0; c < 3; c++)
                out[3 * i + c] = v[i][c];
        return out;
    }

    void _setFluidVelocityBytes(PyObject* u, PyObject* v, PyObject* w) {
        std::vector<double> parts[3];
        PyObject* objects[3] = {u, v, w};
        for (int c = 0; c < 3; c++) {
            Py_buffer view;
            if (PyObject_GetBuffer(objects[c], &view, PyBUF_C_CONTIGUOUS) != 0)
                throw OpenMM::OpenMMException("SELMChannelIntegrator.setFluidVelocity: the arrays must be contiguous float64");
            parts[c].resize(view.len / sizeof(double));
            std::memcpy(parts[c].data(), view.buf, sizeof(double) * parts[c].size());
            PyBuffer_Release(&view);
        }
        $self->setFluidVelocity(parts[0], parts[1], parts[2]);
    }

    %pythoncode %{
    def getFluidVelocity(self):
        """The fluid velocity (nm/ps) as numpy arrays (u, v, w) of shapes (Nx, Ny, Nz), (Nx, Ny, Nz), (Nx, Ny, Nz-1),
        indexed [i, j, k] with i along x. u[i, j, k] sits on the x-face at (i h, (j+1/2) h, (k+1/2) h), v on the y-face
        at ((i+1/2) h, j h, (k+1/2) h), w on the z-face at ((i+1/2) h, (j+1/2) h, (k+1) h); w = 0 on the walls."""
        import numpy
        nx, ny, nz = self.getGridSize()
        shapes = ((nx, ny, nz), (nx, ny, nz), (nx, ny, nz - 1))
        return tuple(numpy.frombuffer(b, dtype=numpy.float64).reshape(s).copy() for b, s in zip(self._fluidVelocityBytes(), shapes))

    def setFluidVelocity(self, u, v, w):
        """Sets the fluid velocity (nm/ps) from arrays shaped as getFluidVelocity() returns them; the field is
        projected onto the discretely divergence-free fields. Non-finite values, values beyond
        sqrt(DBL_MAX / (faces max(1, rho h^3))) nm/ps (past which the kinetic energy or the projection overflows) and
        complex arrays are refused (SELMError), naming the component, the face and the bound."""
        import numpy
        nx, ny, nz = self.getGridSize()
        shapes = ((nx, ny, nz), (nx, ny, nz), (nx, ny, nz - 1))
        arrays = []
        for name, a, s in zip('uvw', (u, v, w), shapes):
            a = _realArray(_inUnit(a, _nanometer / _picosecond), 'setFluidVelocity: ' + name)
            if a.shape != s:
                from ._errors import SELMError
                raise SELMError('SELMChannelIntegrator.setFluidVelocity: %s has shape %s, the grid needs %s' % (name, a.shape, s))
            arrays.append(a)
        self._setFluidVelocityBytes(*arrays)

    def setFluidBodyForce(self, force):
        """A uniform force per volume on the fluid (kJ/mol/nm^4; a Vec3, a 3-sequence or a Quantity of one), a mean
        pressure gradient driving a Poiseuille flow; x and y only (a z component is refused: the walls take it up as
        pressure)."""
        self._setFluidBodyForce(*_vector3(force, _forcePerVolume, 'setFluidBodyForce'))

    def getFluidBodyForce(self):
        """The fluid body force, a Vec3 Quantity in kJ/mol/nm^4."""
        import openmm
        return _unit.Quantity(openmm.Vec3(*self._fluidBodyForce()), _forcePerVolume)

    def setWallVelocities(self, lower, upper):
        """The tangential velocities (nm/ps; Vec3s, 3-sequences or Quantities) of the walls at z = 0 and z = Nz h,
        driving a Couette flow; their z components must be 0."""
        self._setWallVelocities(*(_vector3(lower, _velocity, 'setWallVelocities: lower') + _vector3(upper, _velocity, 'setWallVelocities: upper')))

    def getWallVelocities(self):
        """(lower, upper): the walls' velocities, Vec3 Quantities in nm/ps."""
        import openmm
        v = self._wallVelocities()
        return _unit.Quantity(openmm.Vec3(*v[:3]), _velocity), _unit.Quantity(openmm.Vec3(*v[3:]), _velocity)

    def getWallShearStress(self):
        """The tangential force per area (kJ/mol/nm^3) the fluid exerted on the walls over the last step, a numpy array
        (2, 3): row 0 the lower wall (z = 0), row 1 the upper; the z column is 0. Its mean is f H/2 on each wall in
        Poiseuille flow and +-mu (U_upper - U_lower)/H in Couette flow; zero before the first step."""
        import numpy
        return numpy.array(self._wallShearStress()).reshape(2, 3)

    def getStepAveragedVelocities(self):
        """(X^{n+1} - X^n)/dt of the last step for every particle (nm/ps), as a numpy array (N, 3), without the
        cancellation of differencing positions. At steady state under a force this, not the State's (post-exchange)
        velocity, is the grand mobility times the force."""
        import numpy
        return numpy.array(self._stepAveragedVelocities()).reshape(-1, 3)

    def computeSteadyVelocities(self, forces):
        """The direct deterministic mobility probe. forces: one 3-vector per particle of the System (kJ/mol/nm;
        an array of shape (N, 3), a list of Vec3, or a Quantity). Returns the steady particle velocities (nm/ps) at the
        Context's current positions as a numpy array (N, 3): the grand mobility times the forces from one steady Stokes
        solve, M F + F_i/drag_i with each particle's own drag (M F for 'steady-stokes'); fixed particles get 0. It takes the
        parameters of the last step (a change, such as setParticleDrag, takes effect at the next step). The simulation state
        is not changed."""
        import numpy
        f = _realArray(_inUnit(forces, _unit.kilojoule_per_mole / _unit.nanometer), 'computeSteadyVelocities: forces')
        if f.ndim != 2 or f.shape[1] != 3:
            from ._errors import SELMError
            raise SELMError('SELMChannelIntegrator.computeSteadyVelocities: forces must have shape (N, 3), got %s' % (f.shape,))
        return numpy.array(self._steadyVelocities(f.ravel().tolist())).reshape(-1, 3)

    def __getstate__(self):
        from openmm import XmlSerializer
        return XmlSerializer.serialize(self)

    def __setstate__(self, serializationString):
        from openmm import XmlSerializer
        other = SELMChannelIntegrator._adopt(XmlSerializer._deserializeIntegrator(serializationString))
        self.this = other.this

    def __copy__(self):
        from openmm import XmlSerializer
        return SELMChannelIntegrator._adopt(XmlSerializer._cloneIntegrator(self))

    def __deepcopy__(self, memo):
        return self.__copy__()

    @staticmethod
    def _adopt(integrator):
        """Takes ownership of the C++ object behind a plain openmm.Integrator and returns it as this class."""
        real = SELMChannelIntegrator._cast(integrator)
        if real is None:
            return integrator
        integrator.thisown = False
        real.thisown = True
        return real
    %}
}

// Imported by itself (pickle names this module, not the package), the module still loads the kernel plugins;
// imported through openmmselm._plugin, this finds that module already under way and returns at once.
%pythoncode %{
from . import _plugin  # noqa: E402,F401
%}
