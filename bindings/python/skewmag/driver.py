"""The driver API (include/skewmag/driver.h) from Python: the library's
simulated AK8963 bus with Python functions as the field each chip senses,
the AK8963 driver, and the acquisition that reads n chips per tick and can
fuse the set.

    bus = SimBus()
    for addr in (0x0C, 0x0D, 0x0E):
        bus.add_chip(addr, lambda t: (20.0, -5.0, 40.0))
    chips = [Ak8963(bus, addr) for addr in (0x0C, 0x0D, 0x0E)]
    acq = Acquisition(chips)
    acq.start()
    t, fields, flags, out = acq.step(fusion)

Objects keep what they depend on alive (a driver its bus, an acquisition
its drivers), so the C rules about lifetimes hold without care from the
caller. One thread at a time per bus and its drivers, as the C API says.
"""
import math

from . import SkewmagError, _check, _tolist, Output
from ._lib import ffi, lib

# One C-callable trampoline for every chip: ctx is a handle to the Python
# function. An exception must not cross into C; the chip then senses zero.
_field_fns = {}


@ffi.callback("void(void *, double, double *)")
def _field_trampoline(ctx, t_s, out):
    fn = ffi.from_handle(ctx)
    try:
        v = [float(x) for x in _tolist(fn(t_s))]
        if len(v) != 3 or not all(math.isfinite(x) for x in v):
            v = [0.0, 0.0, 0.0]
    except Exception:  # noqa: BLE001 - reported as a zero field, never raised into C
        v = [0.0, 0.0, 0.0]
    out[0], out[1], out[2] = v


def _sized(ctype):
    p = ffi.new(ctype + " *")
    p.struct_size = ffi.sizeof(ctype)
    return p


class SimBus:
    """skewmag_simbus: simulated chips on a simulated clock (starts at 0 µs,
    advances only in sleeps and transfers)."""

    FAULTS = {name[len("SKEWMAG_SIM_FAULT_"):].lower(): value
              for name, value in ffi.typeof("skewmag_sim_fault").relements.items()
              if not name.endswith("MAX_ENUM")}

    def __init__(self):
        p = ffi.new("skewmag_simbus **")
        _check(lib.skewmag_simbus_create(p))
        self._bus = ffi.gc(p[0], lib.skewmag_simbus_destroy)
        self._handles = []  # keep the field functions alive with the bus

    def add_chip(self, addr, field, noise_ut=0.0, seed=1):
        """Adds an AK8963 at `addr` sensing field(t_s) -> (x, y, z) µT in the
        chip's frame."""
        cfg = _sized("skewmag_simchip_config")
        _check(lib.skewmag_simchip_config_default(cfg))
        cfg.noise_ut = noise_ut
        cfg.seed = seed
        handle = ffi.new_handle(field)
        _check(lib.skewmag_simbus_add_chip(self._bus, addr, _field_trampoline, handle, cfg))
        self._handles.append(handle)

    def inject_fault(self, addr, fault, count=1, value=0):
        """fault: a skewmag_sim_fault name ("nack", "timeout", "wrong_wia",
        "no_drdy", "bit_flip", "overflow", "self_reset", "none") or value."""
        code = self.FAULTS[fault] if isinstance(fault, str) else int(fault)
        _check(lib.skewmag_simbus_inject_fault(self._bus, addr, code, count, value))

    def now_us(self):
        t = ffi.new("uint64_t *")
        _check(lib.skewmag_simbus_now_us(self._bus, t))
        return t[0]

    def transport(self):
        t = _sized("skewmag_transport")
        _check(lib.skewmag_simbus_transport(self._bus, t))
        return t


class Ak8963:
    """One AK8963 driver on `bus` (a SimBus) at `addr`; settings are the
    skewmag_ak8963_config fields by name over the defaults."""

    def __init__(self, bus, addr, **settings):
        cfg = _sized("skewmag_ak8963_config")
        _check(lib.skewmag_ak8963_config_default(cfg))
        for key, value in settings.items():
            if key == "struct_size" or not hasattr(cfg, key):
                raise TypeError("Ak8963() got an unexpected setting %r" % key)
            setattr(cfg, key, value)
        p = ffi.new("skewmag_ak8963 **")
        _check(lib.skewmag_ak8963_create(cfg, bus.transport(), addr, p))
        self._dev = ffi.gc(p[0], lib.skewmag_ak8963_destroy)
        self._bus = bus  # the driver calls into the bus: keep it alive
        self.addr = addr

    def start(self):
        _check(lib.skewmag_ak8963_start(self._dev))

    def read(self, timeout_us=0):
        """(field_ut, flags, t_us); raises SkewmagError (ERR_OVERFLOW, ...)."""
        s = _sized("skewmag_ak8963_sample")
        _check(lib.skewmag_ak8963_read(self._dev, timeout_us, s))
        return tuple(s.field_ut), s.flags, s.t_us

    def self_test(self):
        """The verdict as a dict; raises SkewmagError(ERR_SELF_TEST) on failure
        with the dict as its `result` attribute."""
        r = _sized("skewmag_ak8963_self_test")
        status = lib.skewmag_ak8963_self_test_run(self._dev, r)
        result = {"passed": bool(r.passed), "failed_axes": r.failed_axes,
                  "value_lsb": tuple(r.value_lsb), "excess_lsb": tuple(r.excess_lsb)}
        if status != lib.SKEWMAG_OK:
            e = SkewmagError(status)
            e.result = result
            raise e
        return result

    def stats(self):
        s = _sized("skewmag_ak8963_stats")
        _check(lib.skewmag_ak8963_get_stats(self._dev, s))
        return {name: (tuple(getattr(s, name)) if name in ("asa", "asa_factor") else getattr(s, name))
                for name, _ in ffi.typeof("skewmag_ak8963_stats").fields if name != "struct_size"}


class Acquisition:
    """n drivers read into one sample set per tick (skewmag_acquisition)."""

    def __init__(self, sensors, rate_hz=None):
        cfg = _sized("skewmag_acquisition_config")
        _check(lib.skewmag_acquisition_config_default(cfg))
        cfg.sensor_count = len(sensors)
        if rate_hz is not None:
            cfg.rate_hz = rate_hz
        devs = ffi.new("skewmag_ak8963 *[]", [s._dev for s in sensors])
        p = ffi.new("skewmag_acquisition **")
        _check(lib.skewmag_acquisition_create(cfg, devs, p))
        self._acq = ffi.gc(p[0], lib.skewmag_acquisition_destroy)
        self._sensors = list(sensors)
        self._set = _sized("skewmag_sample_set")
        self._out = _sized("skewmag_output")

    def start(self):
        """Starts every sensor; a failed one is MISSING and retried later
        (its error is raised, the acquisition still runs)."""
        _check(lib.skewmag_acquisition_start(self._acq))

    def step(self, fusion=None):
        """Waits for the next tick, reads every sensor and, with a Fusion,
        fuses the set: (t, fields, flags, Output or None)."""
        handle = fusion._live() if fusion is not None else ffi.NULL
        out = self._out if fusion is not None else ffi.NULL
        _check(lib.skewmag_acquisition_step(self._acq, self._set, handle, out))
        n = self._set.sensor_count
        fields = [tuple(self._set.field_ut[k]) for k in range(n)]
        flags = [self._set.flags[k] for k in range(n)]
        return self._set.t, fields, flags, (Output(self._out, fusion.sensor_count) if fusion else None)
