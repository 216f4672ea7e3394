# uvtool in a Makefile-driven asset pipeline: pattern rules over a folder of meshes.
#
#   make -C docs/examples -j2                        # sample_meshes/ -> docs/examples/out/
#   make -C docs/examples -j2 MESHES=/path/to/assets OUT=/tmp/atlas UVTOOL=.venv/bin/uvtool
#   make -C docs/examples -k -j2 MESHES=../../../shared/meshes/dirty   # -k: go on past bad files
#
# Under `make -j` each uvtool command uses one process (it reads make's MAKEFLAGS), so make's
# jobs do not each start a pool per core; set UVTOOL_WORKERS=N to give every command N.
# `uvtool batch` does the same job on one machine or a Dask cluster: docs/batch.md.
#
# Every rule writes its target atomically (uvtool never leaves a partial file), so an
# interrupted make resumes cleanly and `make -j` is safe; make skips what is up to date.

UVTOOL ?= uvtool
MESHES ?= ../../sample_meshes
OUT    ?= out
SIZE   ?= 256

SRC     := $(wildcard $(MESHES)/*.obj $(MESHES)/*.off $(MESHES)/*.ply $(MESHES)/*.stl)
NAMES   := $(basename $(notdir $(SRC)))
UV      := $(NAMES:%=$(OUT)/%-uv.obj)
RENDERS := $(NAMES:%=$(OUT)/%-render.png)
LAYOUTS := $(NAMES:%=$(OUT)/%-layout.png)

# the morph and deform examples need the sample bar (sample_meshes/)
BAR := $(wildcard $(MESHES)/bar-straight.obj)

.PHONY: all unwrap render morph deform clean
all: unwrap render $(if $(BAR),morph deform)

unwrap: $(UV)
render: $(RENDERS) $(LAYOUTS)

$(OUT):
	mkdir -p $@

# unwrap every mesh (a disk gets one chart, anything else an atlas), with its JSON report;
# one rule per input format, make picks the one whose source exists
define unwrap_rule
$(OUT)/%-uv.obj: $(MESHES)/%.$(1) | $(OUT)
	$(UVTOOL) -q unwrap $$< -o $$@ --report $(OUT)/$$*-uv.json
endef
$(foreach ext,obj off ply stl,$(eval $(call unwrap_rule,$(ext))))

# look at it: checkerboard render and UV layout
$(OUT)/%-render.png: $(OUT)/%-uv.obj
	$(UVTOOL) -q checker-render $< -o $@ --size $(SIZE)

$(OUT)/%-layout.png: $(OUT)/%-uv.obj
	$(UVTOOL) -q layout $< -o $@ --size $(SIZE)

# in-betweens of two poses of one mesh (the first, unwrapped, gives the frames its UVs)
morph: $(OUT)/bar-morph/frame_0004.obj
$(OUT)/bar-morph/frame_0004.obj: $(OUT)/bar-straight-uv.obj $(MESHES)/bar-twisted.obj
	$(UVTOOL) -q morph $^ -o $(OUT)/bar-morph --frames 5 --report $(OUT)/bar-morph.json

# a handle deformation described in JSON
deform: $(OUT)/bar-twist.obj
$(OUT)/bar-twist.obj: $(OUT)/bar-straight-uv.obj $(MESHES)/bar-twist.json
	$(UVTOOL) -q deform $< -o $@ --handles $(MESHES)/bar-twist.json --method arap --report $(OUT)/bar-twist.json

clean:
	rm -rf $(OUT)
