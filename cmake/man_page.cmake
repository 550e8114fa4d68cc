# Writes the man page retarget(1) from `retarget --help`: cmake -DRETARGET=<exe> -DVERSION=<v>
# -DOUT=<retarget.1> -P man_page.cmake. The help is the reference; the page adds where the
# full contract is.
execute_process(COMMAND ${RETARGET} --help OUTPUT_VARIABLE help RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "${RETARGET} --help failed")
endif()
# roff: a backslash is written \e, a line starting with . or ' is escaped.
string(REPLACE "\\" "\\e" help "${help}")
string(REGEX REPLACE "\n([.'])" "\n\\\\&\\1" help "${help}")
string(TIMESTAMP today "%Y-%m-%d" UTC)
file(WRITE ${OUT} ".TH RETARGET 1 \"${today}\" \"retarget ${VERSION}\" \"User Commands\"
.SH NAME
retarget \\- re-target a reference video's head pose and expression onto a subject from a few photos
.SH SYNOPSIS
.B retarget
\\-\\-input ref.mp4 \\-\\-rig subject/ [\\-o out.mp4] [options]
.SH DESCRIPTION
.nf
${help}
.fi
.SH FILES
.TP
.I /usr/share/retarget/
the shipped models (YuNet face detector, the compiled 68-point landmark model) and
default.yaml, every configuration key with its default
.SH SEE ALSO
ffmpeg(1); /usr/share/doc/retarget/ (README.md and docs/: the command line, the rig
folder, conventions, the report, bad input, live streams)
")
