# arduino-cli's sketch project file (docs.arduino.cc,
# "Sketch project file"). In this folder
# `arduino-cli compile` builds with the pinned profile
# below (it installs arduino:avr (1.8.8) into its own
# cache the first time); `arduino-cli compile --fqbn
# arduino:avr:mega:cpu=atmega2560`
# uses the core you have installed instead.
profiles:
  arduino-mega:
    notes: Arduino Mega 2560, exported by bvq
    fqbn: arduino:avr:mega:cpu=atmega2560
    platforms:
      - platform: arduino:avr (1.8.8)
default_profile: arduino-mega
