# arduino-cli's sketch project file (docs.arduino.cc,
# "Sketch project file"). In this folder
# `arduino-cli compile` builds with the pinned profile
# below (it installs arduino:avr (1.8.8) into its own
# cache the first time); `arduino-cli compile --fqbn
# arduino:avr:nano:cpu=atmega328`
# uses the core you have installed instead.
profiles:
  arduino-nano:
    notes: Arduino Nano, exported by bvq
    fqbn: arduino:avr:nano:cpu=atmega328
    platforms:
      - platform: arduino:avr (1.8.8)
default_profile: arduino-nano
