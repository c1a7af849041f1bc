"""The settings' vocabulary on the Python side: keyword arguments to the text that the library's
option tables (sortlast.hpp's options_table, render.hpp's settings_table) parse and check, and
back. The tables themselves come from the extension modules, so no name is written here."""


def _describe(value):
    return f"{value!r} ({type(value).__name__})"


def text_of(row, value):
    """The table's text for `value` of setting `row` (a dict of name, type, ...); raises TypeError
    naming the setting for a value of the wrong kind. None is a list's empty value only."""
    name, kind = row["name"], row["type"]
    if kind == "word":
        if not isinstance(value, str):
            raise TypeError(f"{name} must be a str, got {_describe(value)}")
        return value
    if kind == "flag":
        if not isinstance(value, bool):
            raise TypeError(f"{name} must be True or False, got {_describe(value)}")
        return "true" if value else "false"
    if kind in ("integer", "number"):
        if isinstance(value, bool) or not isinstance(value, (int, float)) or (kind == "integer" and int(value) != value):
            raise TypeError(f"{name} must be {'an int' if kind == 'integer' else 'a number'}, got {_describe(value)}")
        return str(int(value)) if kind == "integer" else repr(float(value))
    if value is None:
        return ""
    try:
        if isinstance(value, (str, bytes)):
            raise TypeError
        items = list(value)
    except TypeError:
        raise TypeError(f"{name} must be a sequence of {'ints' if kind == 'integers' else 'numbers'} or None, "
                        f"got {_describe(value)}") from None
    # A list of lists (clip_planes=[(0, 0, 1, 5), (1, 0, 0, 2)]) is its items one after the other.
    flat = []
    for v in items:
        if kind == "numbers" and not isinstance(v, (str, bytes, bool, int, float)) and hasattr(v, "__iter__"):
            flat.extend(v)
        else:
            flat.append(v)
    return ",".join(text_of({"name": name, "type": "integer" if kind == "integers" else "number"}, v) for v in flat)


def texts(table, values):
    """[(name, text)] for the keyword arguments `values`; raises ValueError for a name the table
    has not and TypeError for a value of the wrong kind (None is refused but for a list)."""
    rows = {row["name"]: row for row in table}
    out = []
    for name, value in values.items():
        if name not in rows:
            raise ValueError(f"unknown setting {name!r} (expected one of {', '.join(rows)})")
        out.append((name, text_of(rows[name], value)))
    return out


def typed(table, text_by_name):
    """The settings {name: text} as Python values of their rows' types."""
    kinds = {row["name"]: row["type"] for row in table}
    out = {}
    for name, text in text_by_name.items():
        kind = kinds[name]
        if kind == "flag":
            out[name] = text == "true"
        elif kind == "integer":
            out[name] = int(text)
        elif kind == "number":
            out[name] = float(text)
        elif kind in ("integers", "numbers"):
            cast = int if kind == "integers" else float
            out[name] = tuple(cast(v) for v in text.split(",")) if text else ()
        else:
            out[name] = text
    return out
