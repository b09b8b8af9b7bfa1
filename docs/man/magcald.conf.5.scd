magcald.conf(5)

; SPDX-License-Identifier: GPL-3.0-or-later
; The source of magcald.conf(5): scdoc turns it into the man page at build time (CMake).
; tests/integration/check-man-pages.sh fails when the parser accepts a [Section] Key= that is
; not a "*Key=*" item under its "## [Section]" heading here (and when a key here is refused).

# NAME

magcald.conf - configuration of the magcald compass daemon

# SYNOPSIS

_/etc/magcald/magcald.conf_

# DESCRIPTION

*magcald run* (the daemon, see *magcald*(8)) reads this file at start and again on
*SIGHUP* (*systemctl reload magcald*). *magcald calibrate* reads it too, for *Device=*,
*Chip=* and the *[Location]*.

The file is in the usual INI form: *[Section]* headings, then *Key=Value* lines.
Comments start with *#* or *;* at the start of a line, or *;* after a value. Section and key
names are case-sensitive.

Every key is optional: a missing key, or a missing file, keeps the default given below.
Unknown sections, unknown keys, a key set twice and a bad value are errors naming the file, the
line, the key and what is allowed; the daemon then does not start. On a reload a bad file is
refused with the reason in the journal and the old settings are kept. *Device=*, *Address=*
and *Chip=* (and the accelerometer's *Chip=* and *Address=*) are fixed while the daemon runs:
change them and restart.

The package installs a sample with every key and its default,
_/etc/magcald/magcald.conf_, as a conffile.

Without *--config*, *magcald run* and *magcald calibrate* read the file named by
*$MAGCALD_CONFIG* instead, when that is set.

# SECTIONS AND KEYS

## [Sensor]

The magnetometer.

*Device=*_PATH_
	The i2c-dev node the chip is on, or a simulated board: *sim* (an HMC5883L),
	*sim:hmc5883l*, *sim:qmc5883l*, *sim:gy271* (the magnetometer alone), *sim:gy87* (an
	HMC5883L behind an MPU6050's I2C bypass) or *sim:gy85* (an HMC5883L beside an ADXL345).
	Not empty. Overridden by *magcald run --device*. The systemd unit allows only
	_/dev/i2c-1_ (*DeviceAllow=*): for another bus, add a drop-in allowing it too.
	Default: _/dev/i2c-1_.

*Chip=*_auto|HMC5883L|QMC5883L_
	The chip. *auto* probes address 0x1e for an HMC5883L's identification "H43", then 0x0d for
	a QMC5883L's chip ID. Most boards sold as "HMC5883L" (GY-271, GY-273) carry a QMC5883L.
	Case-insensitive. Default: *auto*.

*Address=*_ADDRESS_
	The chip's 7-bit I2C address, decimal or hexadecimal with *0x*, in 0x08..0x77.
	Default: the chip's own (HMC5883L 0x1e, QMC5883L 0x0d).

*Gain=*_LSB_PER_GAUSS_
	The gain. HMC5883L: 1370, 1090, 820, 660, 440, 390, 330 or 230 (±0.88 to ±8.1 G), default
	1090 (±1.3 G). QMC5883L: 12000 (±2 G, the default) or 3000 (±8 G). Lower it only near
	magnets (*State* *saturated*). A value no chip has is refused when the file is read; with
	*Chip=auto*, a value the chip found does not have is a *device-error* naming that chip's
	values.

*Averaging=*_1|2|4|8_
	HMC5883L only: measurements the chip averages per output. Default: *8*.

*Oversampling=*_64|128|256|512_
	QMC5883L only: the over-sample ratio. Default: *512* (the lowest noise).

*SampleRate=*_HZ_
	Samples the daemon reads per second, 0.1 to 75 (HMC5883L) or 200 (QMC5883L). The chip runs
	at the slowest of its output rates (HMC5883L 0.75, 1.5, 3, 7.5, 15, 30, 75 Hz; QMC5883L 10,
	50, 100, 200 Hz) that is at least this. Default: *15*.

*MountRotation=*_ROLL PITCH YAW_
	How the sensor sits in the body (x forward, y left, z up), three angles in degrees, each
	from -360 to 360: body = Rz(yaw) Ry(pitch) Rx(roll) sensor, applied after the calibration. A
	board turned 90 degrees to the left: *MountRotation=0 0 90*. Default: *0 0 0*.

## [Compass]

The heading and the disturbance check.

*Declination=*_DEGREES|auto_
	Magnetic declination in degrees, east positive, in [-180, 180]:
	*TrueHeading* = *Heading* + this. *auto*: the World Magnetic Model's for today at the
	*[Location]*, refreshed daily (needs a location; 0 with a warning in *StateDetail* when the
	model is unavailable). A number is used even with a location. Default: *0* without a
	location, *auto* with one.

*DisturbanceThreshold=*_PERCENT|off_
	*State* becomes *disturbed* when the field strength departs from the expected one (the
	model's with a location, else the calibration's mean field) by more than this many percent,
	1 to 100 (a trailing *%* is allowed), or *off*. Default: *10*.

*InclinationThreshold=*_DEGREES|off_
	... or when the inclination departs by more than this many degrees, 0.1 to 90 (judged only
	with a location), or *off* (for a sensor that is not level). Default: the angle matching
	*DisturbanceThreshold*, atan(10 %) = 5.7 degrees.

*DisturbanceHoldSec=*_SECONDS_
	How long a departure must last before *disturbed* is entered, and a return before it is
	left, 0 to 60. Default: *1*.

## [Location]

Where the sensor is, for *Declination=auto* and the expected field. No location by default;
*Latitude=* and *Longitude=* go together, and the other keys need them.

*Latitude=*_DEGREES_
	Geodetic latitude, north positive, in [-90, 90].

*Longitude=*_DEGREES_
	Longitude, east positive, in [-180, 360].

*AltitudeKm=*_KM_
	Height above the WGS-84 ellipsoid, -1 to 850. Default: *0*.

*Model=*_PATH_
	The World Magnetic Model coefficient file, an absolute path. Default: *$MAGCALD_WMM_FILE*,
	else the installed _/usr/share/magcald/WMM2025.COF_.

## [Accelerometer]

For a heading that is right when the board is not level (tilt compensation).

*Chip=*_auto|none|MPU6050|MPU6500|MPU9250|ADXL345_
	*auto* probes 0x68 and 0x69 (the MPU6050 family), then 0x53 and 0x1d (ADXL345), and runs
	without one when nothing answers (the heading then assumes a level body; *TiltState* says
	*none*). *none*: never look. A named chip that does not answer is a fault. On GY-86 and
	GY-87 boards the magnetometer answers only once the MPU's I2C bypass is on: the daemon
	switches it on before it looks for the magnetometer, whatever this key says.
	Default: *auto*.

*Address=*_ADDRESS_
	The accelerometer's 7-bit address, when not the chip's usual one (0x08..0x77).

*Range=*_2|4|8|16_
	Full scale in g. Default: *2* (the finest, and plenty for a compass).

*Filter=*_HZ_
	Low-pass bandwidth in Hz, 1 to 500 (each chip rounds down to its own table).
	Default: the chip's for a compass (21 Hz on an MPU6050).

*MountRotation=*_ROLL PITCH YAW_
	Accelerometer frame to magnetometer frame, degrees, while the accelerometer is
	uncalibrated; *magcald calibrate* measures it on the brick's faces. Default: *0 0 0*.

*TiltHoldSec=*_SECONDS_
	While the body accelerates, the last steady tilt is used for this long (0 to 60), then
	there is no heading until the body is still again. Default: *2*.

## [Gyroscope]

The MPU's gyroscope and the attitude filter (x-io Fusion).

*Enabled=*_auto|no_
	*auto*: an MPU's gyroscope (GY-87, GY-86, GY-521) is read through its FIFO and fused with
	the accelerometer and the magnetometer, so the heading holds while the body moves
	(*Attitude*, *RateOfTurn*, *FilterState*). *no*: the accelerometer-only tilt compensation.
	An ADXL345 has none. Default: *auto*.

*Range=*_250|500|1000|2000_
	Full scale in degrees per second. Default: *500*.

*Rate=*_HZ_
	The FIFO's sample rate, 50 to 200; the accelerometer then samples at it too.
	Default: *100*.

## [Service]

The D-Bus service.

*SignalRate=*_HZ_
	At most this many *PropertiesChanged* signals per second, 0.1 to 1000; each carries the
	properties whose value changed since the last one. Default: *10*.

*CalibrationPath=*_PATH_
	The calibration file (written by *magcald calibrate* and the *SetCalibration* method,
	which keep the previous one as _PATH.bak_), an absolute path.
	Default: _/var/lib/magcald/calibration.conf_.

## [Nmea]

NMEA 0183 heading sentences for boats' instruments, gpsd, OpenCPN and Signal K, over UDP and
TCP. Off until *Udp=* or *Tcp=* names where they go (the other keys alone are an error). Under
systemd the service has no network (*PrivateNetwork=yes*) until the drop-in
_/usr/share/doc/magcald/examples/magcald-nmea.conf_ is installed as
_/etc/systemd/system/magcald.service.d/nmea.conf_. Nothing is sent while there is no valid
heading (never a sentence with empty fields). Listening on the network is a security
decision: the TCP server binds to 127.0.0.1 unless an address is given.

*Sentences=*_LIST_
	The sentences, separated by blanks or commas, each at most once, sent in the order HDG
	HDM HDT ROT XDR. *HDG*: the magnetic heading, with the declination as variation when it
	is known; *HDM*: the magnetic heading alone; *HDT*: the true heading, only when the
	declination is known (*Declination=* a number, or the model's); *ROT*: the rate of turn,
	with a gyroscope; *XDR*: pitch (PTCH) and roll (ROLL), with an accelerometer.
	Default: *HDG HDT ROT XDR*.

*Talker=*_ID_
	The talker ID, two upper-case letters or digits. gpsd 3.22 silently drops *HE*, *AP* and
	*HN*. Default: *HC* (heading compass).

*Rate=*_HZ_
	Sentence sets a second, 0.1 to 50. Default: *10*.

*Udp=*_ADDRESS[:PORT]_
	Send each sentence set as a datagram to this numeric address (host names are not looked
	up), unicast or broadcast (*192.168.1.255:10110*), IPv6 as *[::1]:10110*; the port 1 to
	65535, default 10110. No default: no UDP output.

*Tcp=*_[ADDRESS:]PORT_
	A TCP server on this port (0: the kernel picks one, and the log says which), on
	127.0.0.1 unless an address is given (*0.0.0.0* for every network: anyone there may then
	read the heading). No default: no TCP server.

*MaxClients=*_N_
	TCP clients at once, 1 to 64; one that stops reading is dropped once 8 KiB wait for it or
	it has read nothing for 3 s. Default: *8*.

## [Compat]

*SensorProxy=*_yes|no_
	Also serve the iio-sensor-proxy compass interface (name *net.hadess.SensorProxy*, object
	_/net/hadess/SensorProxy/Compass_, interface *net.hadess.SensorProxy.Compass*), for
	desktop programs such as geoclue: *CompassHeading* is the magnetic heading, -1 while there
	is none. Needs the bus policy _magcald-sensorproxy.conf_ (installed); only user *geoclue*
	(and root) may claim the compass. Refused, with an error naming the owner, while another
	program (a real iio-sensor-proxy) owns the name; magcald's own interface is served either
	way. A reload turns it on or off, or tries the name again. Default: *no*.

# EXAMPLE

A QMC5883L board on the Pi's bus 1, mounted turned 90 degrees to the left, with a location
for the declination:

```
[Sensor]
Device=/dev/i2c-1
Chip=QMC5883L
MountRotation=0 0 90

[Location]
Latitude=52.16
Longitude=4.49
```

# FILES

_/etc/magcald/magcald.conf_
	This file.

_/var/lib/magcald/calibration.conf_
	The calibration (*[Service] CalibrationPath=*).

_/usr/share/magcald/WMM2025.COF_
	The World Magnetic Model coefficients (*[Location] Model=*).

_/usr/share/doc/magcald/examples/magcald-nmea.conf_
	The systemd drop-in that gives the service the network for *[Nmea]*.

# SEE ALSO

*magcald*(8), *systemctl*(1)
