"""Case-format I/O: load_case, save_case, load_reference, save_reference, and the file readers."""
from .case import Case, Reference, load_case, load_furniture, load_reference, load_scene, save_case, save_reference
from .images import read_depth, read_mask, read_rgb, write_depth, write_mask, write_rgb
from .jsonio import read_json, write_json

__all__ = ["Case", "Reference", "load_case", "load_scene", "load_furniture", "load_reference", "save_case",
           "save_reference", "read_rgb", "read_depth", "read_mask", "write_rgb", "write_depth", "write_mask",
           "read_json", "write_json"]
