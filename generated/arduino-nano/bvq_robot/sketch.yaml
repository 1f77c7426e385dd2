# arduino-cli reads this: `arduino-cli compile` in
# this folder needs no --fqbn.
default_fqbn: arduino:avr:nano:cpu=atmega328
