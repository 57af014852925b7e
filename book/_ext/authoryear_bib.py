"""Author-year labels in the reference list, to match the author-year citations in the text.

sphinxcontrib-bibtex cites ``author_year`` in the text (``bibtex_reference_style``) but labels
the list with the formatting style's labels (``[AMH98]`` for ``alpha``, ``[1]`` for ``plain``).
This registers a pybtex formatting style ``authoryear``, the ``plain`` style with labels
"Adams et al. 1998", and ``_config.yml`` selects it (``bibtex_default_style``).
"""

from pybtex.plugin import register_plugin
from pybtex.style.formatting.plain import Style as PlainStyle
from pybtex.style.labels import BaseLabelStyle


def _last(person) -> str:
    name = " ".join(person.last_names) or " ".join(person.first_names)
    return "".join(ch for ch in name if ch not in "{}")


class AuthorYearLabels(BaseLabelStyle):
    def format_labels(self, sorted_entries):
        for entry in sorted_entries:
            people = entry.persons.get("author") or entry.persons.get("editor") or []
            names = [_last(p) for p in people]
            if not names:
                who = entry.fields.get("title", entry.key)[:20]
            elif len(names) == 1:
                who = names[0]
            elif len(names) == 2:
                who = f"{names[0]} and {names[1]}"
            else:
                who = f"{names[0]} et al."
            yield f"{who} {entry.fields.get('year', '')}".strip()


class AuthorYearStyle(PlainStyle):
    default_label_style = AuthorYearLabels


def setup(app):
    register_plugin("pybtex.style.labels", "authoryear", AuthorYearLabels)
    register_plugin("pybtex.style.formatting", "authoryear", AuthorYearStyle)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
