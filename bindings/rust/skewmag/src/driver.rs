//! From the I²C bus to sample sets (`include/skewmag/driver.h`): a
//! [`Transport`] (the library's register-level AK8963 simulator
//! [`SimBus`], or Rust code that owns a bus through [`I2cBridge`]), one
//! [`Ak8963`] driver per chip, and an [`Acquisition`] that reads n chips
//! into one timestamped [`SampleSet`] per tick and can fuse it.
//!
//! Lifetimes carry the C rules: a transport borrows the bus behind it, a
//! driver borrows the transport's bus, an acquisition borrows its drivers
//! exclusively. A bus and its drivers are used by one thread at a time, so
//! none of these types is `Sync`, and those that borrow a bus are not `Send`.
//!
//! ```
//! use skewmag::driver::{Acquisition, AcquisitionConfig, Ak8963, Ak8963Config, SimBus};
//! use skewmag::{Config, Fusion};
//!
//! # fn main() -> Result<(), skewmag::Error> {
//! // Three simulated chips at 0x0C..0x0E, each sensing a constant field.
//! let bus = SimBus::new()?;
//! for addr in 0x0C..=0x0E {
//!     bus.add_chip(addr, |_t| [20.0, -5.0, 40.0], None)?;
//! }
//! let transport = bus.transport()?;
//! let mut chips = Vec::new();
//! for addr in 0x0C..=0x0E {
//!     chips.push(Ak8963::new(&Ak8963Config::default(), &transport, addr)?);
//! }
//! let mut acq = Acquisition::new(&AcquisitionConfig::default(), &mut chips)?;
//! acq.start()?;
//! let mut fusion = Fusion::new(&Config::new())?;
//! let (set, out) = acq.step_fused(&mut fusion)?;
//! assert_eq!(set.as_raw().sensor_count, 3);
//! assert!(out.heading_deg() >= 0.0 && out.heading_deg() < 360.0);
//! # Ok(())
//! # }
//! ```

use core::cell::UnsafeCell;
use core::ffi::c_void;
use core::marker::PhantomData;
use core::mem::MaybeUninit;
use core::ptr::NonNull;
use std::panic::{catch_unwind, AssertUnwindSafe};

use crate::{check, sys, Error, Fusion, Output, Result, SampleSet};

fn zeroed_sized<T>(size_field: impl FnOnce(&mut T) -> &mut u32) -> T {
    // Every struct here is plain C data for which all-zero is a valid value.
    let mut v: T = unsafe { MaybeUninit::zeroed().assume_init() };
    *size_field(&mut v) = core::mem::size_of::<T>() as u32;
    v
}

/// A register bus as the driver sees it (`skewmag_transport`), borrowing
/// whatever implements it for `'bus`. Cheap to copy: the driver copies it.
#[derive(Clone, Copy)]
pub struct Transport<'bus> {
    raw: sys::skewmag_transport,
    _bus: PhantomData<&'bus ()>,
}

impl<'bus> Transport<'bus> {
    /// The C struct (valid while `'bus` is).
    pub fn as_raw(&self) -> &sys::skewmag_transport {
        &self.raw
    }
    /// Reads `buf.len()` (1..=255) bytes from register `reg` of the device at `addr`.
    pub fn read_regs(&self, addr: u8, reg: u8, buf: &mut [u8]) -> Result<()> {
        let f = self.raw.read_regs.ok_or(Error::Null)?;
        check(unsafe { f(self.raw.ctx, addr, reg, buf.as_mut_ptr(), buf.len()) })
    }
    /// Writes one register.
    pub fn write_reg(&self, addr: u8, reg: u8, value: u8) -> Result<()> {
        let f = self.raw.write_reg.ok_or(Error::Null)?;
        check(unsafe { f(self.raw.ctx, addr, reg, value) })
    }
    /// Sleeps at least `us` µs on the transport's clock.
    pub fn sleep_us(&self, us: u32) {
        if let Some(f) = self.raw.sleep_us {
            unsafe { f(self.raw.ctx, us) }
        }
    }
    /// The transport's monotonic clock, µs.
    pub fn now_us(&self) -> u64 {
        self.raw.now_us.map(|f| unsafe { f(self.raw.ctx) }).unwrap_or(0)
    }
}

// ---------------------------------------------------------------------------
// The simulated bus

/// Faults a simulated chip can be told to produce (`skewmag_sim_fault`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SimFault {
    /// Clears every fault of the chip.
    None,
    /// The next `count` transfers are NACKed.
    Nack,
    /// The next `count` transfers hang until the bus timeout.
    Timeout,
    /// WIA reads `value` for `count` reads.
    WrongWia,
    /// Conversions never complete (count 0 clears).
    NoDrdy,
    /// The next `count` bursts get bit `value % 8` of byte `value / 8` flipped.
    BitFlip,
    /// The next `count` conversions report HOFL.
    Overflow,
    /// A power-on reset after `value` µs.
    SelfReset,
}

impl SimFault {
    fn to_raw(self) -> sys::skewmag_sim_fault {
        match self {
            SimFault::None => sys::SKEWMAG_SIM_FAULT_NONE,
            SimFault::Nack => sys::SKEWMAG_SIM_FAULT_NACK,
            SimFault::Timeout => sys::SKEWMAG_SIM_FAULT_TIMEOUT,
            SimFault::WrongWia => sys::SKEWMAG_SIM_FAULT_WRONG_WIA,
            SimFault::NoDrdy => sys::SKEWMAG_SIM_FAULT_NO_DRDY,
            SimFault::BitFlip => sys::SKEWMAG_SIM_FAULT_BIT_FLIP,
            SimFault::Overflow => sys::SKEWMAG_SIM_FAULT_OVERFLOW,
            SimFault::SelfReset => sys::SKEWMAG_SIM_FAULT_SELF_RESET,
        }
    }
}

/// A simulated chip's settings (`skewmag_simchip_config`), from the defaults.
#[derive(Clone, Copy, Debug)]
pub struct SimChipConfig(sys::skewmag_simchip_config);

impl Default for SimChipConfig {
    fn default() -> Self {
        let mut c = zeroed_sized(|c: &mut sys::skewmag_simchip_config| &mut c.struct_size);
        let st = unsafe { sys::skewmag_simchip_config_default(&mut c) };
        debug_assert_eq!(st, sys::SKEWMAG_OK);
        SimChipConfig(c)
    }
}

impl SimChipConfig {
    /// Gaussian noise per axis, µT rms, and its seed.
    pub fn with_noise(mut self, noise_ut: f64, seed: u64) -> Self {
        self.0.noise_ut = noise_ut;
        self.0.seed = seed;
        self
    }
    /// The C struct, for the fields without a setter.
    pub fn as_raw_mut(&mut self) -> &mut sys::skewmag_simchip_config {
        &mut self.0
    }
}

type FieldFn = Box<dyn FnMut(f64) -> [f64; 3] + Send>;

/// The library's register-level AK8963 simulator: a bus of simulated chips
/// on a simulated clock (`skewmag_simbus`). Freed on drop.
pub struct SimBus {
    raw: NonNull<sys::skewmag_simbus>,
    // The chips' field closures, boxed twice so each has a stable thin
    // pointer to hand to C as ctx; UnsafeCell because C calls them through
    // a shared &SimBus. The outer Box is what keeps the address stable
    // when the Vec grows, hence the allow.
    #[allow(clippy::vec_box)]
    fields: UnsafeCell<Vec<Box<FieldFn>>>,
}

// The bus and its closures may move to another thread as a whole.
unsafe impl Send for SimBus {}

impl Drop for SimBus {
    fn drop(&mut self) {
        unsafe { sys::skewmag_simbus_destroy(self.raw.as_ptr()) }
    }
}

unsafe extern "C" fn field_trampoline(ctx: *mut c_void, t_s: f64, out: *mut f64) {
    let f = &mut *(ctx as *mut FieldFn);
    // A panic must not unwind into C; the chip then senses zero.
    let v = catch_unwind(AssertUnwindSafe(|| f(t_s))).unwrap_or([0.0; 3]);
    let v = if v.iter().all(|x| x.is_finite()) { v } else { [0.0; 3] };
    core::ptr::copy_nonoverlapping(v.as_ptr(), out, 3);
}

impl SimBus {
    /// An empty bus whose clock starts at 0 µs.
    pub fn new() -> Result<Self> {
        let mut raw = core::ptr::null_mut();
        check(unsafe { sys::skewmag_simbus_create(&mut raw) })?;
        Ok(SimBus { raw: NonNull::new(raw).ok_or(Error::Internal)?, fields: UnsafeCell::new(Vec::new()) })
    }

    /// Adds an AK8963 at `addr` sensing `field(t_s)` (µT, chip frame; a
    /// non-finite value or a panic reads as zero).
    pub fn add_chip<F>(&self, addr: u8, field: F, config: Option<&SimChipConfig>) -> Result<()>
    where
        F: FnMut(f64) -> [f64; 3] + Send + 'static,
    {
        let mut boxed: Box<FieldFn> = Box::new(Box::new(field));
        let ctx = (&mut *boxed) as *mut FieldFn as *mut c_void;
        let cfg = config.map(|c| &c.0 as *const _).unwrap_or(core::ptr::null());
        check(unsafe { sys::skewmag_simbus_add_chip(self.raw.as_ptr(), addr, Some(field_trampoline), ctx, cfg) })?;
        // Not reentrant: C only calls the closures from transfers, never
        // while this method runs.
        unsafe { (*self.fields.get()).push(boxed) };
        Ok(())
    }

    /// Adds an MPU-9250 register model at `mpu_addr`.
    pub fn add_mpu9250(&self, mpu_addr: u8) -> Result<()> {
        check(unsafe { sys::skewmag_simbus_add_mpu9250(self.raw.as_ptr(), mpu_addr) })
    }

    /// The bus's transport, borrowing the bus.
    pub fn transport(&self) -> Result<Transport<'_>> {
        let mut raw = zeroed_sized(|t: &mut sys::skewmag_transport| &mut t.struct_size);
        check(unsafe { sys::skewmag_simbus_transport(self.raw.as_ptr(), &mut raw) })?;
        Ok(Transport { raw, _bus: PhantomData })
    }

    /// Injects a fault into the chip at `addr` (see [`SimFault`]).
    pub fn inject_fault(&self, addr: u8, fault: SimFault, count: u32, value: u32) -> Result<()> {
        check(unsafe { sys::skewmag_simbus_inject_fault(self.raw.as_ptr(), addr, fault.to_raw(), count, value) })
    }

    /// The simulated clock, µs.
    pub fn now_us(&self) -> Result<u64> {
        let mut t = 0;
        check(unsafe { sys::skewmag_simbus_now_us(self.raw.as_ptr(), &mut t) })?;
        Ok(t)
    }

    /// What the chip at `addr` saw (`skewmag_simchip_stats`).
    pub fn chip_stats(&self, addr: u8) -> Result<sys::skewmag_simchip_stats> {
        let mut s = zeroed_sized(|s: &mut sys::skewmag_simchip_stats| &mut s.struct_size);
        check(unsafe { sys::skewmag_simbus_chip_stats(self.raw.as_ptr(), addr, &mut s) })?;
        Ok(s)
    }
}

// ---------------------------------------------------------------------------
// Rust code that owns the bus: the transport implemented in Rust

/// Why a bus transfer failed, as the driver distinguishes it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BusErrorKind {
    /// NACK, arbitration loss, any other failure: `SKEWMAG_ERR_BUS`.
    Bus,
    /// The transfer did not finish in time: `SKEWMAG_ERR_TIMEOUT`.
    Timeout,
}

/// An I²C bus error that can say what kind it is (embedded-hal's
/// `i2c::Error::kind`, reduced to what the driver distinguishes).
pub trait I2cError: core::fmt::Debug {
    /// The kind of failure.
    fn kind(&self) -> BusErrorKind {
        BusErrorKind::Bus
    }
}

/// The part of embedded-hal 1.0's `I2c` trait the driver needs (7-bit
/// addresses). embedded-hal itself is not used: no crate registry is
/// reachable here and this crate has no dependencies. An adapter for a real
/// embedded-hal bus is two lines per method.
pub trait I2c {
    /// The bus's error.
    type Error: I2cError;
    /// Writes `write`, then (repeated start) reads `read.len()` bytes.
    fn write_read(&mut self, address: u8, write: &[u8], read: &mut [u8]) -> core::result::Result<(), Self::Error>;
    /// Writes `bytes` in one transaction.
    fn write(&mut self, address: u8, bytes: &[u8]) -> core::result::Result<(), Self::Error>;
}

/// Time for the driver: embedded-hal's `DelayNs` plus a monotonic clock
/// (the driver computes its deadlines from it).
pub trait Timer {
    /// Waits at least `us` microseconds.
    fn delay_us(&mut self, us: u32);
    /// A monotonic microsecond clock (any epoch).
    fn now_us(&mut self) -> u64;
}

/// A Rust-owned bus and timer handed to the C driver: implements
/// `skewmag_transport` with `extern "C"` callbacks into `B` and `T`.
pub struct I2cBridge<B: I2c, T: Timer> {
    inner: Box<UnsafeCell<(B, T)>>,
}

// Moving the bridge moves the bus and timer; it is never shared (no Sync).
unsafe impl<B: I2c + Send, T: Timer + Send> Send for I2cBridge<B, T> {}

fn bus_status<E: I2cError>(r: core::result::Result<(), E>) -> sys::skewmag_status {
    match r {
        Ok(()) => sys::SKEWMAG_OK,
        Err(e) => match e.kind() {
            BusErrorKind::Bus => sys::SKEWMAG_ERR_BUS,
            BusErrorKind::Timeout => sys::SKEWMAG_ERR_TIMEOUT,
        },
    }
}

// The C driver calls one callback at a time per transport (driver.h,
// "Threads"), so the &mut taken from ctx is unique while it runs. A panic
// becomes a bus error rather than unwinding into C++.
unsafe extern "C" fn bridge_read<B: I2c, T: Timer>(ctx: *mut c_void, addr: u8, reg: u8, buf: *mut u8, len: usize) -> sys::skewmag_status {
    let (bus, _) = &mut *(ctx as *mut (B, T));
    if buf.is_null() || len == 0 {
        return sys::SKEWMAG_ERR_INVALID_ARGUMENT;
    }
    let read = core::slice::from_raw_parts_mut(buf, len);
    catch_unwind(AssertUnwindSafe(|| bus_status(bus.write_read(addr, &[reg], read)))).unwrap_or(sys::SKEWMAG_ERR_BUS)
}
unsafe extern "C" fn bridge_write<B: I2c, T: Timer>(ctx: *mut c_void, addr: u8, reg: u8, value: u8) -> sys::skewmag_status {
    let (bus, _) = &mut *(ctx as *mut (B, T));
    catch_unwind(AssertUnwindSafe(|| bus_status(bus.write(addr, &[reg, value])))).unwrap_or(sys::SKEWMAG_ERR_BUS)
}
unsafe extern "C" fn bridge_sleep<B: I2c, T: Timer>(ctx: *mut c_void, us: u32) {
    let (_, timer) = &mut *(ctx as *mut (B, T));
    let _ = catch_unwind(AssertUnwindSafe(|| timer.delay_us(us)));
}
unsafe extern "C" fn bridge_now<B: I2c, T: Timer>(ctx: *mut c_void) -> u64 {
    let (_, timer) = &mut *(ctx as *mut (B, T));
    catch_unwind(AssertUnwindSafe(|| timer.now_us())).unwrap_or(0)
}

impl<B: I2c, T: Timer> I2cBridge<B, T> {
    /// Takes ownership of the bus and the timer.
    pub fn new(bus: B, timer: T) -> Self {
        I2cBridge { inner: Box::new(UnsafeCell::new((bus, timer))) }
    }
    /// The transport, borrowing the bridge: drivers made from it cannot
    /// outlive it, and while they exist the bus is theirs.
    pub fn transport(&self) -> Transport<'_> {
        let mut raw = zeroed_sized(|t: &mut sys::skewmag_transport| &mut t.struct_size);
        raw.ctx = self.inner.get() as *mut c_void;
        raw.read_regs = Some(bridge_read::<B, T>);
        raw.write_reg = Some(bridge_write::<B, T>);
        raw.sleep_us = Some(bridge_sleep::<B, T>);
        raw.now_us = Some(bridge_now::<B, T>);
        Transport { raw, _bus: PhantomData }
    }
    /// Gives the bus and the timer back (no driver can still hold them).
    pub fn into_inner(self) -> (B, T) {
        self.inner.into_inner()
    }
}

// ---------------------------------------------------------------------------
// The AK8963 driver

/// The chip's measurement modes (`skewmag_ak8963_mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ak8963Mode {
    /// Power-down.
    PowerDown,
    /// One conversion per read.
    Single,
    /// Continuous measurement mode 1, 8 Hz.
    Continuous8Hz,
    /// Continuous measurement mode 2, 100 Hz.
    Continuous100Hz,
    /// Conversion on a TRG pin edge.
    ExternalTrigger,
}

impl Ak8963Mode {
    fn to_raw(self) -> sys::skewmag_ak8963_mode {
        match self {
            Ak8963Mode::PowerDown => sys::SKEWMAG_AK8963_MODE_POWER_DOWN,
            Ak8963Mode::Single => sys::SKEWMAG_AK8963_MODE_SINGLE,
            Ak8963Mode::Continuous8Hz => sys::SKEWMAG_AK8963_MODE_CONTINUOUS_8HZ,
            Ak8963Mode::Continuous100Hz => sys::SKEWMAG_AK8963_MODE_CONTINUOUS_100HZ,
            Ak8963Mode::ExternalTrigger => sys::SKEWMAG_AK8963_MODE_EXTERNAL_TRIGGER,
        }
    }
}

/// Driver settings (`skewmag_ak8963_config`), from the defaults.
#[derive(Clone, Copy, Debug)]
pub struct Ak8963Config(sys::skewmag_ak8963_config);

impl Default for Ak8963Config {
    fn default() -> Self {
        let mut c = zeroed_sized(|c: &mut sys::skewmag_ak8963_config| &mut c.struct_size);
        let st = unsafe { sys::skewmag_ak8963_config_default(&mut c) };
        debug_assert_eq!(st, sys::SKEWMAG_OK);
        Ak8963Config(c)
    }
}

impl Ak8963Config {
    /// The mode `start` leaves the chip in.
    pub fn with_mode(mut self, mode: Ak8963Mode) -> Self {
        self.0.mode = mode.to_raw();
        self
    }
    /// 14 or 16 bit output.
    pub fn with_output_bits(mut self, bits: u32) -> Self {
        self.0.output_bits = bits;
        self
    }
    /// The C struct, for the fields without a setter.
    pub fn as_raw_mut(&mut self) -> &mut sys::skewmag_ak8963_config {
        &mut self.0
    }
}

/// One driver read (`skewmag_ak8963_sample`).
#[derive(Clone, Copy, Debug)]
pub struct Ak8963Sample(sys::skewmag_ak8963_sample);

impl Ak8963Sample {
    /// ST1.DOR: a sample was skipped before this one.
    pub const FLAG_DOR: u32 = sys::SKEWMAG_AK8963_FLAG_DOR;
    /// ST2.HOFL: magnetic overflow.
    pub const FLAG_HOFL: u32 = sys::SKEWMAG_AK8963_FLAG_HOFL;
    /// Sensitivity-adjusted field, chip frame, µT (zero on overflow).
    pub fn field_ut(&self) -> [f64; 3] {
        self.0.field_ut
    }
    /// HX, HY, HZ as read, LSB.
    pub fn raw(&self) -> [i32; 3] {
        self.0.raw
    }
    /// `FLAG_*` bits.
    pub fn flags(&self) -> u32 {
        self.0.flags
    }
    /// The transport clock when the burst was read, µs.
    pub fn t_us(&self) -> u64 {
        self.0.t_us
    }
}

/// The datasheet self-test's verdict (`skewmag_ak8963_self_test`).
pub type SelfTest = sys::skewmag_ak8963_self_test;

/// One AK8963 on a transport (`skewmag_ak8963`). Freed on drop.
pub struct Ak8963<'bus> {
    raw: NonNull<sys::skewmag_ak8963>,
    _bus: PhantomData<&'bus ()>,
}

// Not Send/Sync: the bus it borrows is one thread's (raw pointer default).

impl Drop for Ak8963<'_> {
    fn drop(&mut self) {
        unsafe { sys::skewmag_ak8963_destroy(self.raw.as_ptr()) }
    }
}

impl<'bus> Ak8963<'bus> {
    /// A driver for the chip at `addr` (no transfer yet; call `start`).
    pub fn new(config: &Ak8963Config, transport: &Transport<'bus>, addr: u8) -> Result<Self> {
        let mut raw = core::ptr::null_mut();
        check(unsafe { sys::skewmag_ak8963_create(&config.0, &transport.raw, addr, &mut raw) })?;
        Ok(Ak8963 { raw: NonNull::new(raw).ok_or(Error::Internal)?, _bus: PhantomData })
    }
    /// Reset, WIA, fuse ROM, mode (bounded in time).
    pub fn start(&mut self) -> Result<()> {
        check(unsafe { sys::skewmag_ak8963_start(self.raw.as_ptr()) })
    }
    /// Changes the mode through power-down.
    pub fn set_mode(&mut self, mode: Ak8963Mode) -> Result<()> {
        check(unsafe { sys::skewmag_ak8963_set_mode(self.raw.as_ptr(), mode.to_raw()) })
    }
    /// Waits at most `timeout_us` (0: the configured bound) for data and
    /// reads one sample. An overflow is `Err(Error::Overflow)`.
    pub fn read(&mut self, timeout_us: u32) -> Result<Ak8963Sample> {
        let mut s = zeroed_sized(|s: &mut sys::skewmag_ak8963_sample| &mut s.struct_size);
        check(unsafe { sys::skewmag_ak8963_read(self.raw.as_ptr(), timeout_us, &mut s) })?;
        Ok(Ak8963Sample(s))
    }
    /// Runs the datasheet self-test. `Ok` carries the passing result;
    /// `Err((Error::SelfTest, result))` says which axis failed by how much.
    pub fn self_test(&mut self) -> core::result::Result<SelfTest, (Error, SelfTest)> {
        let mut r = zeroed_sized(|r: &mut SelfTest| &mut r.struct_size);
        match check(unsafe { sys::skewmag_ak8963_self_test_run(self.raw.as_ptr(), &mut r) }) {
            Ok(()) => Ok(r),
            Err(e) => Err((e, r)),
        }
    }
    /// The driver's counters and the fuse-ROM values.
    pub fn stats(&self) -> Result<sys::skewmag_ak8963_stats> {
        let mut s = zeroed_sized(|s: &mut sys::skewmag_ak8963_stats| &mut s.struct_size);
        check(unsafe { sys::skewmag_ak8963_get_stats(self.raw.as_ptr(), &mut s) })?;
        Ok(s)
    }
}

// ---------------------------------------------------------------------------
// Acquisition

/// Acquisition settings (`skewmag_acquisition_config`), from the defaults.
#[derive(Clone, Copy, Debug)]
pub struct AcquisitionConfig(sys::skewmag_acquisition_config);

impl Default for AcquisitionConfig {
    fn default() -> Self {
        let mut c = zeroed_sized(|c: &mut sys::skewmag_acquisition_config| &mut c.struct_size);
        let st = unsafe { sys::skewmag_acquisition_config_default(&mut c) };
        debug_assert_eq!(st, sys::SKEWMAG_OK);
        AcquisitionConfig(c)
    }
}

impl AcquisitionConfig {
    /// Tick rate, Hz, (0, 200].
    pub fn with_rate_hz(mut self, rate_hz: f64) -> Self {
        self.0.rate_hz = rate_hz;
        self
    }
    /// The C struct, for the fields without a setter.
    pub fn as_raw_mut(&mut self) -> &mut sys::skewmag_acquisition_config {
        &mut self.0
    }
}

/// n drivers read into one sample set per tick (`skewmag_acquisition`),
/// borrowing the drivers exclusively. Freed on drop.
pub struct Acquisition<'d, 'bus> {
    raw: NonNull<sys::skewmag_acquisition>,
    _sensors: PhantomData<&'d mut [Ak8963<'bus>]>,
}

impl Drop for Acquisition<'_, '_> {
    fn drop(&mut self) {
        unsafe { sys::skewmag_acquisition_destroy(self.raw.as_ptr()) }
    }
}

impl<'d, 'bus> Acquisition<'d, 'bus> {
    /// An acquisition over `sensors` (sensor k fills slot k); the sensor
    /// count is `sensors.len()`.
    pub fn new(config: &AcquisitionConfig, sensors: &'d mut [Ak8963<'bus>]) -> Result<Self> {
        if sensors.is_empty() || sensors.len() > crate::MAX_SENSORS {
            return Err(Error::OutOfRange);
        }
        let mut c = config.0;
        c.sensor_count = sensors.len() as u32;
        let mut ptrs = [core::ptr::null_mut(); crate::MAX_SENSORS];
        for (p, s) in ptrs.iter_mut().zip(sensors.iter()) {
            *p = s.raw.as_ptr();
        }
        let mut raw = core::ptr::null_mut();
        check(unsafe { sys::skewmag_acquisition_create(&c, ptrs.as_ptr(), &mut raw) })?;
        Ok(Acquisition { raw: NonNull::new(raw).ok_or(Error::Internal)?, _sensors: PhantomData })
    }
    /// Starts every sensor; a sensor that fails is MISSING and retried
    /// later, and its error is returned (the acquisition still runs).
    pub fn start(&mut self) -> Result<()> {
        check(unsafe { sys::skewmag_acquisition_start(self.raw.as_ptr()) })
    }
    /// Waits for the next tick and reads every sensor.
    pub fn step(&mut self) -> Result<SampleSet> {
        let mut set = SampleSet::new(0.0, &[])?;
        check(unsafe { sys::skewmag_acquisition_step(self.raw.as_ptr(), &mut set.0, core::ptr::null_mut(), core::ptr::null_mut()) })?;
        Ok(set)
    }
    /// As `step`, and fuses the set.
    pub fn step_fused(&mut self, fusion: &mut Fusion<'_>) -> Result<(SampleSet, Output)> {
        let mut set = SampleSet::new(0.0, &[])?;
        let mut out = Output::default();
        check(unsafe { sys::skewmag_acquisition_step(self.raw.as_ptr(), &mut set.0, fusion.as_ptr(), &mut out.0) })?;
        Ok((set, out))
    }
}
