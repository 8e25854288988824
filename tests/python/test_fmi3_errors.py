"""The FMI 3.0 builds refuse bad calls as the FMI 2.0 builds do: a status, never a
crash, and a logMessage naming the cause with the FMI 3.0 function name. Also the
FMU state (saved states say which build wrote them) and the directional and adjoint
derivatives against central differences."""

import ctypes
import math
from ctypes import POINTER, byref, c_double, c_uint32, c_uint8, cast

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64, fmi3IntermediateUpdateCallback, fmi3LogMessageCallback

from fmu_support import FMU_DIR, PLANT_FMU, require_file

PLANT3 = FMU_DIR / "fmi3" / "InvertedPendulum.fmu"
CONTROLLER3 = FMU_DIR / "fmi3" / "NonlinearController.fmu"
FMI3_ERROR, FMI3_DISCARD = 3, 2

LOG = []


def _log(_env, status, category, message):
    LOG.append((status, category.decode(), message.decode()))


class Instance:
    """One FMI 3.0 Co-Simulation instance with its log."""

    def __init__(self, path, tmp_path, log=True):
        self.md = read_model_description(str(require_file(path)))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU3Slave(
            guid=self.md.instantiationToken,
            unzipDirectory=extract(str(path), unzipdir=str(tmp_path)),
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName="fmi3-test",
        )
        self.callback = fmi3LogMessageCallback(_log)
        if log:
            self.fmu.instantiate(logMessage=self.callback)
        else:
            # A NULL logMessage is allowed in FMI 3.0: nothing is logged then.
            self.fmu.component = self.fmu.fmi3InstantiateCoSimulation(
                b"fmi3-test", self.md.instantiationToken.encode(), None, False, False, False, False, None, 0, None,
                fmi3LogMessageCallback(), fmi3IntermediateUpdateCallback(),
            )
            assert self.fmu.component, "instantiation with a NULL logMessage failed"

    def vr(self, name):
        return self.vars[name].valueReference

    def init(self, **start):
        for name, value in start.items():
            self.fmu.setFloat64([self.vr(name)], [value])
        self.fmu.enterInitializationMode(startTime=0.0)
        self.fmu.exitInitializationMode()
        return self

    def free(self):
        self.fmu.freeInstance()


def refused(call, *keywords, status=FMI3_ERROR):
    since = len(LOG)
    with pytest.raises(FMICallException) as info:
        call()
    assert info.value.status == status, f"{info.value.function} returned {info.value.status}"
    text = " ".join(m for _, _, m in LOG[since:])
    for k in keywords:
        assert k in text, f"no message with {k!r}; logged: {LOG[since:]}"
    return text


def test_bad_calls_are_refused_with_fmi3_names(tmp_path):
    p = Instance(PLANT3, tmp_path)
    try:
        refused(lambda: p.fmu.doStep(0.0, 0.02), "fmi3DoStep", "illegal call sequence", "Instantiated")
        refused(lambda: p.fmu.getFloat64([9999]), "fmi3GetFloat64")
        p.init(theta0=0.1)
        refused(lambda: p.fmu.getFloat64([9999]), "unknown value reference 9999")
        refused(lambda: p.fmu.getInt32([p.vr("theta")]), "fmi3GetInt32", "is a Float64, not an Int32")
        refused(lambda: p.fmu.getInt8([p.vr("theta")]), "fmi3GetInt8", "not an Int8")
        refused(lambda: p.fmu.getFloat32([p.vr("time")]), "fmi3GetFloat32", "(time) is a Float64")
        refused(lambda: p.fmu.setFloat64([p.vr("u")], [math.nan]), "fmi3SetFloat64", "must be finite")
        refused(lambda: p.fmu.setFloat64([p.vr("M")], [2.0]), "fixed parameter", "fmi3ExitInitializationMode")
        refused(lambda: p.fmu.setFloat64([p.vr("time")], [1.0]), "independent variable time")
        refused(lambda: p.fmu.setInt32([p.vr("integrator")], [1]), "fmi3SetInt32")
        refused(lambda: p.fmu.enterStepMode(), "fmi3EnterStepMode", "hasEventMode")
        refused(lambda: p.fmu.enterConfigurationMode(), "fmi3EnterConfigurationMode is not supported")
        refused(lambda: p.fmu.getClock([0]), "fmi3GetClock")
        refused(lambda: p.fmu.doStep(0.0, -1.0), "communicationStepSize must be a finite number > 0")
        refused(lambda: p.fmu.doStep(0.5, 0.02), "is not the instance's time")
        # nValues must match: every variable is a scalar.
        vrs = (c_uint32 * 1)(p.vr("theta"))
        out = (c_double * 2)()
        since = len(LOG)
        assert p.fmu.dll.fmi3GetFloat64(p.fmu.component, vrs, 1, out, 2) == FMI3_ERROR
        assert "nValues is 2" in LOG[-1][2], LOG[since:]
        # time reads as the instance's time, and the instance still works.
        p.fmu.doStep(0.0, 0.02)
        assert p.fmu.getFloat64([p.vr("time")]) == [0.02]
        theta = p.fmu.getFloat64([p.vr("theta")])[0]
        assert math.isfinite(theta)
        # time among the table's variables, in any position.
        assert p.fmu.getFloat64([p.vr("theta"), p.vr("time")]) == [theta, 0.02]
        assert p.fmu.getFloat64([p.vr("time"), p.vr("theta"), p.vr("time")]) == [0.02, theta, 0.02]
    finally:
        p.free()
    assert all(cat.startswith("logStatus") or cat == "logCalls" for _, cat, _ in LOG)


def test_null_instance_and_null_log_message(tmp_path):
    p = Instance(PLANT3, tmp_path, log=False)
    try:
        assert p.fmu.dll.fmi3EnterInitializationMode(None, False, 0.0, 0.0, False, 0.0) == FMI3_ERROR
        since = len(LOG)
        # An error with no logger: refused, nothing logged, nothing crashes.
        assert p.fmu.dll.fmi3DoStep(p.fmu.component, 0.0, 0.02, False, None, None, None, None) == FMI3_ERROR
        assert len(LOG) == since
    finally:
        p.free()


def test_wrong_token_and_scheduled_execution_are_refused(tmp_path):
    md = read_model_description(str(require_file(PLANT3)))
    fmu = FMU3Slave(guid="{wrong}", unzipDirectory=extract(str(PLANT3), unzipdir=str(tmp_path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad")
    callback = fmi3LogMessageCallback(_log)
    since = len(LOG)
    assert not fmu.fmi3InstantiateCoSimulation(
        b"bad", b"{wrong}", None, False, False, False, False, None, 0, None, callback, fmi3IntermediateUpdateCallback()
    )
    assert "instantiationToken mismatch" in LOG[-1][2], LOG[since:]
    raw = ctypes.CDLL(fmu.dll._name)
    raw.fmi3InstantiateScheduledExecution.restype = ctypes.c_void_p
    component = raw.fmi3InstantiateScheduledExecution(
        b"se", md.instantiationToken.encode(), None, ctypes.c_bool(False), ctypes.c_bool(False), None, callback, None, None, None
    )
    assert not component
    assert "does not support Scheduled Execution" in LOG[-1][2]


def test_controller_refuses_model_exchange(tmp_path):
    md = read_model_description(str(require_file(CONTROLLER3)))
    assert md.modelExchange is None
    fmu = FMU3Slave(guid=md.instantiationToken, unzipDirectory=extract(str(CONTROLLER3), unzipdir=str(tmp_path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="me")
    callback = fmi3LogMessageCallback(_log)
    raw = ctypes.CDLL(fmu.dll._name)
    raw.fmi3InstantiateModelExchange.restype = ctypes.c_void_p
    assert not raw.fmi3InstantiateModelExchange(
        b"me", md.instantiationToken.encode(), None, ctypes.c_bool(False), ctypes.c_bool(False), None, callback
    )
    assert "does not support Model Exchange" in LOG[-1][2]


def test_non_finite_state_is_discard_with_terminate_simulation(tmp_path):
    """The twin of FMI 2.0's fmi2Discard with fmi2Terminated."""
    p = Instance(PLANT3, tmp_path).init()
    try:
        p.fmu.setFloat64([p.vr("u")], [1e300])
        event, terminate, early, last = fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64()
        for k in range(10):
            status = p.fmu.dll.fmi3DoStep(p.fmu.component, k * 0.02, 0.02, False, byref(event), byref(terminate), byref(early), byref(last))
            if status != 0:
                break
        else:
            pytest.fail("the state stayed finite with u = 1e300 for 10 steps")
        assert status == FMI3_DISCARD
        assert terminate.value and not event.value and not early.value
        assert last.value == pytest.approx(k * 0.02, abs=1e-12)
        refused(lambda: p.fmu.doStep((k + 1) * 0.02, 0.02), "illegal call sequence", "requested termination")
        p.fmu.terminate()
    finally:
        p.free()


def test_fmu_state_round_trip_and_fmi2_state_refused(tmp_path, plant_fmu):
    p = Instance(PLANT3, tmp_path / "a").init(theta0=0.1)
    try:
        for k in range(5):
            p.fmu.doStep(k * 0.02, 0.02)
        state = p.fmu.getFMUState()
        blob = p.fmu.serializeFMUState(state)
        assert bytes(blob[:8]) == b"FMI3STAT"
        theta = p.fmu.getFloat64([p.vr("theta")])[0]
        for k in range(5, 10):
            p.fmu.doStep(k * 0.02, 0.02)
        restored = p.fmu.deserializeFMUState(blob)
        p.fmu.setFMUState(restored)
        assert p.fmu.getFloat64([p.vr("theta")])[0] == theta
        assert p.fmu.getFloat64([p.vr("time")])[0] == pytest.approx(0.1)
        p.fmu.freeFMUState(state)
        p.fmu.freeFMUState(restored)
        # A state of the FMI 2.0 build is refused, with the reason.
        s2 = plant_fmu.slave().initialize(theta0=0.1)
        try:
            blob2 = s2.raw.serializeFMUstate(s2.raw.getFMUstate())
        finally:
            s2.terminate_and_free()
        assert bytes(blob2[:8]) == b"FMI2STAT"
        data = (c_uint8 * len(blob2)).from_buffer_copy(bytes(blob2))
        handle = ctypes.c_void_p()
        since = len(LOG)
        status = p.fmu.dll.fmi3DeserializeFMUState(p.fmu.component, cast(data, POINTER(c_uint8)), len(blob2), byref(handle))
        assert status == FMI3_ERROR and not handle.value
        assert "saved by the FMI 2.0 build" in LOG[-1][2], LOG[since:]
    finally:
        p.free()


def jacobian_by_differences(p, unknowns, knowns, h=1e-6):
    """Central differences of the state derivatives/outputs through restored states."""
    state = p.fmu.getFMUState()
    base = {k: p.fmu.getFloat64([p.vr(k)])[0] for k in knowns}
    columns = []
    for k in knowns:
        values = []
        for sign in (1, -1):
            p.fmu.setFMUState(state)
            p.fmu.setFloat64([p.vr(k)], [base[k] + sign * h])
            values.append([p.fmu.getFloat64([p.vr(u)])[0] for u in unknowns])
        columns.append([(a - b) / (2 * h) for a, b in zip(*values)])
    p.fmu.setFMUState(state)
    p.fmu.freeFMUState(state)
    return [[columns[j][i] for j in range(len(knowns))] for i in range(len(unknowns))]


def test_directional_and_adjoint_derivatives_match_central_differences(tmp_path):
    """Outputs of the controller with respect to its inputs: J from fmi3GetDirectionalDerivative
    (columns) and fmi3GetAdjointDerivative (rows) agree with each other exactly and with
    central differences."""
    c = Instance(CONTROLLER3, tmp_path).init()
    try:
        c.fmu.setFloat64([c.vr("theta"), c.vr("z")], [0.05, 0.01])
        for k in range(3):
            c.fmu.doStep(k * 0.02, 0.02)
        unknowns = [v.name for v in c.md.modelVariables if v.causality == "output" and v.type == "Float64"]
        knowns = [v.name for v in c.md.modelVariables if v.causality == "input"]
        uvr = [c.vr(n) for n in unknowns]
        kvr = [c.vr(n) for n in knowns]
        columns = [c.fmu.getDirectionalDerivative(uvr, kvr, [1.0 if i == j else 0.0 for i in range(len(kvr))]) for j in range(len(kvr))]
        # The adjoint's seed has one value per unknown and its sensitivity one per known
        # (FMPy 0.3.32 defaults nSensitivity to the number of unknowns, so pass it).
        rows = [
            c.fmu.getAdjointDerivative(uvr, kvr, [1.0 if i == r else 0.0 for i in range(len(uvr))], nSensitivity=len(kvr))
            for r in range(len(uvr))
        ]
        for r in range(len(uvr)):
            for j in range(len(kvr)):
                assert rows[r][j] == columns[j][r]
        numeric = jacobian_by_differences(c, unknowns, knowns)
        for r in range(len(uvr)):
            for j in range(len(kvr)):
                assert rows[r][j] == pytest.approx(numeric[r][j], rel=1e-5, abs=1e-6), (unknowns[r], knowns[j])
        refused(lambda: c.fmu.getAdjointDerivative(uvr, kvr, [math.inf] * len(uvr), nSensitivity=len(kvr)), "fmi3GetAdjointDerivative", "the seed must be finite")
        refused(lambda: c.fmu.getAdjointDerivative(uvr, kvr, [1.0] * len(uvr)), "nSensitivity is 3")
    finally:
        c.free()


def test_plant_jacobian_in_model_exchange_matches_central_differences(tmp_path):
    """The plant's state-derivative Jacobian with respect to the states and u, from
    fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative on a Model Exchange
    instance, against central differences of fmi3GetContinuousStateDerivatives."""
    from fmpy.fmi3 import FMU3Model

    md = read_model_description(str(require_file(PLANT3)))
    fmu = FMU3Model(guid=md.instantiationToken, unzipDirectory=extract(str(PLANT3), unzipdir=str(tmp_path)),
                    modelIdentifier=md.modelExchange.modelIdentifier, instanceName="jac")
    fmu.instantiate(logMessage=fmi3LogMessageCallback(_log))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    try:
        fmu.enterInitializationMode(startTime=0.0)
        fmu.exitInitializationMode()
        fmu.enterContinuousTimeMode()
        x0 = [0.3, -0.5, 0.1, 0.2]
        u0 = 1.5
        states = ["theta", "theta_dot", "z", "z_dot"]
        derivatives = [d.variable.name for d in md.derivatives]
        assert [md.modelVariables[[v.name for v in md.modelVariables].index(n)].derivative.name for n in derivatives] == states
        knowns = states + ["u"]

        def derivs(x, u):
            fmu.setContinuousStates((c_double * 4)(*x), 4)
            fmu.setFloat64([vr["u"]], [u])
            dx = (c_double * 4)()
            fmu.getContinuousStateDerivatives(dx, 4)
            return list(dx)

        h = 1e-6
        numeric = [[0.0] * len(knowns) for _ in derivatives]
        for j, k in enumerate(knowns):
            xp, xm, up, um = list(x0), list(x0), u0, u0
            if k == "u":
                up, um = u0 + h, u0 - h
            else:
                xp[j] += h
                xm[j] -= h
            plus, minus = derivs(xp, up), derivs(xm, um)
            for i in range(len(derivatives)):
                numeric[i][j] = (plus[i] - minus[i]) / (2 * h)
        derivs(x0, u0)
        uvr = [vr[n] for n in derivatives]
        kvr = [vr[n] for n in knowns]
        for j in range(len(kvr)):
            column = fmu.getDirectionalDerivative(uvr, kvr, [1.0 if i == j else 0.0 for i in range(len(kvr))])
            for i in range(len(uvr)):
                assert column[i] == pytest.approx(numeric[i][j], rel=1e-6, abs=1e-6), (derivatives[i], knowns[j])
        for i in range(len(uvr)):
            row = fmu.getAdjointDerivative(uvr, kvr, [1.0 if r == i else 0.0 for r in range(len(uvr))], nSensitivity=len(kvr))
            for j in range(len(kvr)):
                assert row[j] == pytest.approx(numeric[i][j], rel=1e-6, abs=1e-6), (derivatives[i], knowns[j])
        fmu.terminate()
    finally:
        fmu.freeInstance()
