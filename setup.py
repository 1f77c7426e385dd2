"""Build hook: ship ``firmware_templates/`` inside the wheel as ``bvq/firmware_templates``.

The templates stay at the repository's top level, where firmware engineers look for them;
everything else about the package is in pyproject.toml. An editable install reads them from
the checkout instead (``bvq.codegen.render.template_dir``).
"""

import shutil
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

HERE = Path(__file__).resolve().parent


class BuildWithTemplates(build_py):
    def run(self):
        super().run()
        if self.editable_mode:  # the checkout's own folder is found at run time
            return
        dest = Path(self.build_lib) / "bvq" / "firmware_templates"
        shutil.rmtree(dest, ignore_errors=True)
        shutil.copytree(HERE / "firmware_templates", dest)


setup(cmdclass={"build_py": BuildWithTemplates})
