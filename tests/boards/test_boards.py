"""The board registry: boards are found, not listed; an unknown name is an error; plugins add boards."""

import types

import pytest

from bvq import boards
from bvq.boards import DEFAULT_BOARD, all_boards, get_board, names, target_of
from bvq.boards.avr import ArduinoAvrBoard
from bvq.boards.base import Board
from bvq.errors import BvqError
from bvq.verify.runners import builder_for, runner_for


def test_every_board_module_is_found():
    found = set(names())
    assert {"arduino-mega", "arduino-uno", "arduino-nano", "stm32f103", "c-header"} <= found
    assert DEFAULT_BOARD in found and names() == tuple(sorted(found))


@pytest.mark.parametrize("bad", ["esp32", "", "Arduino-Mega", None])
def test_unknown_board_is_an_error_not_a_fall_through(bad):
    with pytest.raises(BvqError, match="unknown board"):
        get_board(bad)


def test_a_bare_core_has_no_adc_of_its_own():
    with pytest.raises(BvqError, match="no ADC of its own"):
        target_of("c-header")


@pytest.mark.parametrize("board", all_boards(), ids=lambda b: b.name)
def test_board_facts_are_complete(board):
    """What export, verify, footprint and hil read: present and consistent for every board."""
    if board.ticks:
        assert board.target is not None and board.mcu is not None and board.build is not None
        assert board.build.tools and board.board_files("x", True)
        assert board.mcu.ram_bytes > 0 and board.mcu.flash_bytes > 0
    if board.emulator is not None:
        assert runner_for(board).kind == board.emulator.kind and board.emulator.package  # a kind with a runner
        assert board.core_cc is not None and builder_for(board).kind == board.build.kind
    if isinstance(board, ArduinoAvrBoard):
        board.check_pins(board.default_pins)  # the defaults are valid on their own board
        assert board.build.kind == "arduino" and board.build.fqbn.startswith("arduino:avr:")


def test_uno_and_nano_share_the_mcu_and_pins():
    uno, nano = get_board("arduino-uno"), get_board("arduino-nano")
    assert uno.mcu == nano.mcu and uno.pins == nano.pins and uno.mcu.ram_bytes == 2048
    assert uno.build.fqbn == "arduino:avr:uno" and nano.build.fqbn == "arduino:avr:nano:cpu=atmega328"
    assert uno.emulator.mcu == "atmega328p"
    # D2/D3 (INT0/INT1) stay free for wheel encoders
    assert {2, 3}.isdisjoint(uno.default_pins.all().values())


def test_uno_refuses_motors_on_its_only_16_bit_timer():
    from bvq.boards import BoardOptions

    uno = get_board("arduino-uno")
    with pytest.raises(BvqError, match="arduino-uno: PWM on pins 9, 10 takes timer 1"):
        uno.motor_pins(BoardOptions(pins={"pwm_left": 9}))


class _EntryPoint:
    def __init__(self, name, value, module=None, error=None):
        self.name, self.value, self._module, self._error = name, value, module, error

    def load(self):
        if self._error:
            raise self._error
        return self._module


def test_a_plugin_board_joins_the_registry():
    mod = types.ModuleType("myboard")
    mega = get_board("arduino-mega")
    from dataclasses import replace

    mod.BOARDS = (replace(mega, name="my-mega-clone", title="A Mega clone"),)
    found = boards.discover([_EntryPoint("clone", "myboard", mod)])
    assert found["my-mega-clone"].title == "A Mega clone" and "arduino-mega" in found


def test_broken_plugins_fail_in_one_line():
    with pytest.raises(BvqError, match="board plugin 'x' .* does not load: boom"):
        boards.discover([_EntryPoint("x", "x.y", error=ImportError("boom"))])
    with pytest.raises(BvqError, match="must define BOARDS"):
        boards.discover([_EntryPoint("x", "x.y", types.ModuleType("empty"))])
    dup = types.ModuleType("dup")
    dup.BOARDS = (Board(name="arduino-mega", title="again", target=None),)
    with pytest.raises(BvqError, match="two boards are named 'arduino-mega'"):
        boards.discover([_EntryPoint("dup", "dup", dup)])
