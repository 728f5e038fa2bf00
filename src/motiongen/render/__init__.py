from motiongen.render.stick import render_file, render_filmstrip, render_frames, save_animation

__all__ = ["render_file", "render_filmstrip", "render_frames", "save_animation"]
