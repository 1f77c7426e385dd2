"""``python -m bvq`` is the ``bvq`` command."""

from bvq.cli import main

if __name__ == "__main__":
    main(prog_name="bvq")
