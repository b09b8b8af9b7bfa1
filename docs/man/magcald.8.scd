magcald(8)

; SPDX-License-Identifier: GPL-3.0-or-later
; The source of magcald(8): scdoc turns it into the man page at build time (CMake).
; tests/integration/check-man-pages.sh fails when `magcald SUB --help` lists a long option that
; is not a "*--option*" item under the "## magcald SUB" heading here, or a subcommand with no
; heading. Subcommands on the next line are documented ahead of the code (another branch adds
; them); the check tolerates them only while the binary lacks them: remove them when merged.
; magcald-doc-check: pending-commands

# NAME

magcald - calibrated magnetometer compass daemon on D-Bus, and its tools

# SYNOPSIS

*magcald* *run* [*--config* _FILE_] [*--device* _DEVICE_] [*--bus* _BUS_] [*--verbose*]

*magcald* *calibrate* [_OPTIONS_]

*magcald* *read*|*selftest* *--device* _DEVICE_ [_OPTIONS_]

*magcald* *fit* *--method* _METHOD_ *--input* _CSV_ *--output* _FILE_ [_OPTIONS_]

*magcald* *apply* *--calibration* _FILE_ *--input* _CSV_ [*--output* _CSV_]

*magcald* *field* *--latitude* _DEG_ *--longitude* _DEG_ [_OPTIONS_]

*magcald* *introspect*

*magcald* *status* [*--bus* _BUS_]

*magcald* *watch* [*--json*] [*--once*] [*--bus* _BUS_]

*magcald* [*-h*|*--help*|*--version*]

# DESCRIPTION

*magcald* turns an HMC5883L-class magnetometer (the HMC5883L, or the QMC5883L most boards
sold under that name carry) on a Linux I2C bus into a calibrated compass that any program
can read over D-Bus. With the MPU6050 (or MPU6500, MPU9250) or ADXL345 accelerometer many of
those boards carry, the heading is tilt-compensated; with the MPU's gyroscope it is fused
in an attitude filter and holds while the body moves.

*magcald run* is the daemon, normally started by systemd (*magcald.service*). It publishes
the bus name *org.magcald.Magnetometer1*, object _/org/magcald/Magnetometer1_, interface
*org.magcald.Magnetometer1*, with the properties *Heading*, *TrueHeading*, *Declination*,
*Field*, *State*, *StateDetail*, *Pitch*, *Roll*, the calibration's and the gyroscope's, and
the methods *GetSample*, *ReadRaw*, *ReloadCalibration* and *SetCalibration*. The
introspection XML is installed as
_/usr/share/dbus-1/interfaces/org.magcald.Magnetometer1.xml_. Changing the calibration is
allowed to root and members of group *magcald* only.

The other subcommands are tools: *calibrate* the interactive calibration (it hands the
result to a running daemon), *read* and *selftest* talk to the chip directly, *fit* and
*apply* do the calibration's math offline on CSV files, *field* gives the World Magnetic
Model's field.

Each subcommand takes *-h*, *--help*, which lists its options with their defaults.

# OPTIONS

*-h*, *--help*
	Print the help (of *magcald*, or of the subcommand it follows) and exit 0.

*--version*
	Print the version and exit 0.

# DEVICES

A _DEVICE_ is an i2c-dev node, _/dev/i2c-N_ (_ls /dev/i2c-\*_ lists them; on a Raspberry Pi
the header's bus is _/dev/i2c-1_), or a simulated board, for trying things without
hardware: *sim* (an HMC5883L, turning slowly), *sim:hmc5883l*, *sim:qmc5883l*, *sim:gy271*
(the magnetometer alone), *sim:gy87* (an HMC5883L behind an MPU6050's I2C bypass, with its
gyroscope) or *sim:gy85* (an HMC5883L beside an ADXL345). The *MAGCALD_SIM_\** variables
(*ENVIRONMENT*) steer the simulator.

# COMMANDS

## magcald run

Run the compass daemon: poll the sensor, apply the calibration and the mount rotation, and
serve *org.magcald.Magnetometer1* on D-Bus. It runs until *SIGTERM* or *SIGINT* (exit 0);
*SIGHUP* re-reads the configuration and the calibration (a bad file is refused, the old one
kept). Sensor failures never end it: *State* says what is wrong, reads retry, and a
replugged device is picked up again. It is a *Type=notify* service (READY once the name is
owned, *STATUS=* with the state and heading, the watchdog pinged from its loop). Logs go to
standard error with sd-daemon priority prefixes.

*--config* _FILE_
	The configuration (*magcald.conf*(5)). Default: *$MAGCALD_CONFIG* if set, else
	_/etc/magcald/magcald.conf_; a missing default file is fine (every key has a default),
	a missing named one is an error.

*--device* _DEVICE_
	The I2C device node, or *sim* (see *DEVICES*); overrides *Device=* in the config.

*--bus* _BUS_
	*system* (the default), *session*, or a D-Bus address such as *unix:path=/run/x*.

*--verbose*
	Log debug lines too.

## magcald calibrate

Interactive calibration in the terminal: it guides you through a free rotation and the
faces of a brick (a picture for each face, stillness detection, live progress), fits, gives
a verdict in plain words, and saves atomically (the previous file kept as _FILE.bak_). With
an accelerometer on the board it is calibrated too, on the same faces. When the daemon is
running, readings come through it (*ReadRaw*) and the result is handed to it
(*SetCalibration*); otherwise the chip is read directly.

*--method* _METHOD_
	*seed* (two positions a face), *six-face* (a whole turn a face), *ellipsoid* (the sensor
	turned in every direction, no brick), *hybrid* (that, then the six whole turns),
	*gravity* (that, then still poses in different directions: no brick, needs an
	accelerometer) or *auto* (hybrid's steps, the faces may be skipped; the best fit the
	readings support). Default: *hybrid*.

*--device* _DEVICE_
	The I2C device, or *sim*. Default: *Device=* of the daemon's config. Ignored when the
	daemon is running.

*--address* _ADDRESS_
	The chip's 7-bit I2C address, 0x08 to 0x77. Default: the chip's own (0x1e, 0x0d).

*--chip* _CHIP_
	*auto*, *hmc5883l* or *qmc5883l*. Default: *Chip=* of the daemon's config, else *auto*.

*--samples* _N_
	Readings averaged at each position (seed), at least this many a turn (six-face), three
	times this many at each still pose (gravity); 10 to 100000. Default: 100.

*--record* _FILE.csv_
	Write every reading used to this CSV (*magcald fit*'s format).

*--plot* _FILE.svg_
	Write an SVG of the readings before and after correction.

*--output* _FILE_
	The calibration file to write. Default: the daemon's, _/var/lib/magcald/calibration.conf_.

*--bus* _BUS_
	The D-Bus to look for the daemon on: *system* (default), *session*, or an address.

*--noise* _COUNTS_
	Sensor noise in counts the stillness test allows for, 0.5 to 50. Default: 2.

*--latitude* _DEG_
	Where the readings are taken, geodetic latitude in degrees north: the fit scales to the
	World Magnetic Model's field there and refuses readings far from it. Needs *--longitude*.

*--longitude* _DEG_
	Longitude, degrees east (-180 to 360). Needs *--latitude*.

*--altitude-km* _KM_
	Height above the WGS-84 ellipsoid in km. Default: 0. Needs *--latitude*.

*--model* _FILE_
	The WMM coefficient file. Default: *$MAGCALD_WMM_FILE*, else the installed
	_/usr/share/magcald/WMM2025.COF_. Needs *--latitude*.

*--config* _FILE_
	The daemon's config, for *Device=* and *[Location]*. Default: *$MAGCALD_CONFIG* if set,
	else _/etc/magcald/magcald.conf_, if it exists.

*--yes*
	Answer every prompt, for scripted runs: needs *--device sim*, whose simulated brick
	follows the prompts.

Keys at the prompts: Enter or *y* saves, *r* redoes the last step, *b* goes back a face, *q*
quits without saving.

## magcald read

Print readings from the chip: raw counts and µT, with *--calibration* the corrected field
and heading; with an accelerometer its reading, pitch and roll and the tilt-compensated
heading.

*--device* _DEVICE_
	The I2C device, or *sim* (required).

*--chip* _CHIP_
	*auto* (probe 0x1e for an HMC5883L, then 0x0d for a QMC5883L), *hmc5883l* or *qmc5883l*.
	Default: *auto*.

*--address* _ADDRESS_
	The chip's 7-bit I2C address. Default: the chip's own.

*--accel* _ACCEL_
	The accelerometer: *auto* (probe an MPU6050 family at 0x68 and 0x69, then an ADXL345 at
	0x53 and 0x1d), *none*, *mpu6050*, *mpu6500*, *mpu9250* or *adxl345*. Default: *auto*.

*--count* _N_
	The number of readings; 0: until interrupted. Default: 10.

*--interval-ms* _MS_
	The pause between readings. Default: 100.

*--calibration* _FILE_
	A calibration file to correct the readings with.

*--record* _FILE.csv_
	Write the raw readings with their time to this CSV (t, x,y,z, ax,ay,az and, with a
	gyroscope, every FIFO sample's gx,gy,gz) for *magcald apply* to replay, written when the
	*--count* readings are done.

*--gain* _LSB_PER_GAUSS_
	The gain to configure. Default: the calibration's, else the chip's (1090 HMC5883L, 12000
	QMC5883L).

## magcald selftest

Run the chip's bias self-test (and the accelerometer's, when the board has one) against the
datasheet limits. Exit 0 on PASS, 1 on FAIL.

*--device* _DEVICE_
	The I2C device, or *sim* (required).

*--chip* _CHIP_
	*auto*, *hmc5883l* or *qmc5883l*. Default: *auto*.

*--address* _ADDRESS_
	The chip's 7-bit I2C address. Default: the chip's own.

*--accel* _ACCEL_
	*auto*, *none*, *mpu6050*, *mpu6500*, *mpu9250* or *adxl345*. Default: *auto*.

## magcald fit

Fit a calibration to samples (CSV: x,y,z[,face[,turn]][,ax,ay,az][,pose]) and write the
calibration file.

*--method* _METHOD_
	*seed* (the paper's method), *six-face* (the faces), *ellipsoid* (free rotation: rows
	with no face), *hybrid* (both kinds of rows), *gravity* (free rows and still poses with
	accelerometer readings: the pose column, no brick; needs *--accel-chip*), or *auto* (the
	best the rows support, and why). Required.

*--input* _CSV_
	The sample CSV (raw counts, face, turn). Required.

*--output* _FILE_
	The calibration file to write (atomically), or *-* for standard output. Required.

*--gain* _LSB_PER_GAUSS_
	The gain the samples were recorded at. Default: 1090.

*--keep-backup*
	Copy an existing _OUTPUT_ to _OUTPUT.bak_ first.

*--latitude* _DEG_
	Where the readings were taken; the fit scales to the model's field there and refuses
	readings far from it. Needs *--longitude*.

*--longitude* _DEG_
	Longitude, degrees east (-180 to 360). Needs *--latitude*.

*--altitude-km* _KM_
	Height above the WGS-84 ellipsoid in km. Default: 0.

*--model* _FILE_
	The WMM coefficient file. Default: *$MAGCALD_WMM_FILE*, else the installed one.

*--accel-chip* _CHIP_
	The accelerometer the samples' ax,ay,az were read from (*MPU6050*, *MPU6500*,
	*MPU9250*, *ADXL345*): calibrate it too, on the six faces' mean readings.

## magcald apply

Correct raw samples with a calibration: CSV x,y,z,magnitude,heading (µT, degrees), then
pitch,roll,tilt_heading for samples with ax,ay,az, and for a recording with gx,gy,gz,
replayed through the attitude filter,
fused_heading,fused_pitch,fused_roll,rate_of_turn,filter_state.

*--calibration* _FILE_
	The calibration file (from *magcald fit*). Required.

*--input* _CSV_
	The raw sample CSV (x,y,z counts, ax,ay,az g, t s and gx,gy,gz deg/s; other columns
	ignored). Required.

*--output* _CSV_
	The CSV to write (atomically); *-* or *none*: standard output.

## magcald field

The Earth's field from the World Magnetic Model (WMM2025) at a place and date, as one CSV
row: declination,inclination (degrees), horizontal,north,east,down,total (nT).

*--latitude* _DEG_
	Geodetic latitude, degrees north. Required.

*--longitude* _DEG_
	Longitude, degrees east (-180 to 360). Required.

*--altitude-km* _KM_
	Height above the WGS-84 ellipsoid in km. Default: 0.

*--date* _DATE_
	*YYYY-MM-DD* or a decimal year such as *2027.5*. Default: today (UTC).

*--model* _FILE_
	The WMM coefficient file. Default: *$MAGCALD_WMM_FILE*, else the installed
	_/usr/share/magcald/WMM2025.COF_.

*--allow-outside-validity*
	Extrapolate a date outside the model's validity (with a warning) instead of refusing it.

## magcald introspect

Print the daemon's D-Bus interface (*org.magcald.Magnetometer1*) as introspection XML, from
its real vtable (the build installs this output). No options but *--help*.

## magcald status

One screen for a person, from one *GetAll* of the daemon's properties (sent to the unique
name that owns *org.magcald.Magnetometer1*): the state and why (*State*, *StateDetail*), the
heading and true heading, the declination and its source, pitch and roll and the tilt state
when an accelerometer is there, the attitude filter when a gyroscope is, the calibration with
its method, age ("made 3 days ago"), expected error and file, the chip, device, address and
sample rate, the accelerometer, the location and the field. Wrapped to the terminal's width
on a terminal, whole lines otherwise. When nobody owns the name it says "magcald is not
running on the system bus (no owner of org.magcald.Magnetometer1): start it with systemctl
start magcald" and exits 1.

*--bus* _BUS_
	The D-Bus to read: *system* (default), *session*, or an address.

## magcald watch

Follow the daemon's *PropertiesChanged* signals: first its whole state (one *GetAll*), then
one line per signal with the properties that changed: the time received (UTC, milliseconds),
then _NAME=VALUE_ pairs (numbers to four decimals, *nan* for NaN, strings quoted and escaped,
structs as _(x,y,z)_). Only signals from the unique name that owns
*org.magcald.Magnetometer1* are printed (a signal another connection sends on the same path
and interface is not); when the daemon leaves the bus, and when it comes back (a restart, a
new owner: its whole state is printed again), a notice says so on standard error. Runs until
stopped; exits 1 when the daemon is not running at the start or the bus connection is lost.

*--json*
	Print one JSON object per line, for *jq*(1) and scripts: *"time"* and the changed
	properties with their JSON types (every digit of a number; NaN as *null*; structs as
	arrays).

*--once*
	Print the current state (one line, or one object with *--json*) and exit.

*--bus* _BUS_
	The D-Bus to read: *system* (default), *session*, or an address.

# EXIT STATUS

*0*
	Success; for *calibrate*, the calibration was saved.

*1*
	An error, printed once as "magcald: ..." on standard error; or a failed verdict
	(*selftest* FAIL).

*2*
	A bad command line (unknown subcommand or option, a missing or invalid value), named in
	the message; for *calibrate*, also *q* (or no) at the save question: nothing was written.

*3*
	*calibrate --yes* and the verdict was "redo": nothing was written.

*130*
	*calibrate* was interrupted (Ctrl-C, *SIGINT*, *SIGTERM*): nothing was written.

# ENVIRONMENT

*MAGCALD_CONFIG*
	The config file *run* and *calibrate* read without *--config*.

*MAGCALD_WMM_FILE*
	The World Magnetic Model file, when no *--model* (or *[Location] Model=*) names one.

*DBUS_SYSTEM_BUS_ADDRESS*, *DBUS_SESSION_BUS_ADDRESS*, *XDG_RUNTIME_DIR*
	Where *--bus system* and *--bus session* connect, as sd-bus looks them up.

*MAGCALD_SIM_SEED*
	The simulated sensor's random seed (default 1).

*MAGCALD_SIM_SENSOR*
	The sizes of the simulated sensor's errors, comma-separated _KEY=VALUE_ pairs (each
	>= 0): *gain_mismatch*, *soft_iron*, *nonorthogonality_deg*, *mount_error_deg*,
	*offset_counts*, *noise_counts*.

*MAGCALD_SIM_CONTROL*
	A file or FIFO of commands steering the simulated board, read without blocking.

*MAGCALD_SIM_SPEED*
	How many times faster than the wall clock the simulated chip's time runs, 1 to 50.

*MAGCALD_SIM_CHIP*, *MAGCALD_SIM_BOARD*
	The chip (*hmc5883l*, *qmc5883l*) and board (*gy271*, *gy87*, *gy85*) the LD_PRELOAD
	emulation of _/dev/i2c-N_ starts with (a development tool, not in the package).

# FILES

_/etc/magcald/magcald.conf_
	The daemon's configuration, *magcald.conf*(5).

_/var/lib/magcald/calibration.conf_, _/var/lib/magcald/calibration.conf.bak_
	The calibration the daemon applies, and the one it replaced.

_/usr/share/magcald/WMM2025.COF_
	The World Magnetic Model 2025 coefficients (valid 2025.0 to 2030.0).

_/usr/lib/systemd/system/magcald.service_
	The systemd unit (hardened; *DeviceAllow=/dev/i2c-1*).

_/usr/lib/sysusers.d/magcald.conf_
	The *magcald* system user, member of group *i2c*.

_/usr/share/dbus-1/system.d/org.magcald.Magnetometer1.conf_
	The bus policy.

_/usr/share/dbus-1/interfaces/org.magcald.Magnetometer1.xml_
	The interface's introspection XML.

_/usr/share/doc/magcald/examples/magcald-nmea.conf_
	A systemd drop-in giving the service the network, for the NMEA output
	(*magcald.conf*(5), *[Nmea]*).

# EXAMPLES

Try it without hardware, on the session bus:

```
magcald run --device sim --bus session &
busctl --user get-property org.magcald.Magnetometer1 \\
    /org/magcald/Magnetometer1 org.magcald.Magnetometer1 Heading
```

Calibrate the sensor the installed daemon uses, then read the heading:

```
sudo magcald calibrate
busctl get-property org.magcald.Magnetometer1 /org/magcald/Magnetometer1 \\
    org.magcald.Magnetometer1 Heading
```

The running daemon at a glance, then its heading as it changes, for a script:

```
magcald status
magcald watch --json | jq --unbuffered 'select(.Heading != null) | .Heading'
```

Check a board's chip, then print five calibrated readings:

```
magcald selftest --device /dev/i2c-1
magcald read --device /dev/i2c-1 --count 5 \\
    --calibration /var/lib/magcald/calibration.conf
```

Fit offline, then correct a recording:

```
magcald fit --method auto --input samples.csv --output cal.conf
magcald apply --calibration cal.conf --input samples.csv --output corrected.csv
```

The declination at Leiden on 1 January 2027:

```
magcald field --latitude 52.16 --longitude 4.49 --date 2027-01-01
```

# SEE ALSO

*magcald.conf*(5), *busctl*(1), *systemctl*(1), *i2cdetect*(8)
