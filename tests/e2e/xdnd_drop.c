/* A real XDND drag-and-drop source for the GUI end-to-end tests: drops one file onto an X window the way a
 * file manager does (XdndEnter, XdndPosition, wait for XdndStatus, XdndDrop, answer the target's
 * selection request with a text/uri-list, wait for XdndFinished). xdotool cannot do this (it only moves
 * the pointer), so tests/e2e/gui_files.sh compiles this file with `cc ... -lX11` and skips the drop part
 * when that is not possible.
 *
 *   xdnd_drop WINDOW_ID X Y FILE     (X, Y: root coordinates of the drop point)
 *
 * Exit 0 when the target accepted the drop and said it finished, 1 otherwise (with a message). */
#include <X11/Xatom.h>
#include <X11/Xlib.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>
#include <time.h>

static Display* dpy;
static Atom a_aware, a_enter, a_position, a_status, a_drop, a_finished, a_selection, a_copy, a_uri_list;

static void send_message(Window target, Window source, Atom type, long l1, long l2, long l3, long l4) {
  XEvent e;
  memset(&e, 0, sizeof e);
  e.xclient.type = ClientMessage;
  e.xclient.display = dpy;
  e.xclient.window = target;
  e.xclient.message_type = type;
  e.xclient.format = 32;
  e.xclient.data.l[0] = (long)source;
  e.xclient.data.l[1] = l1;
  e.xclient.data.l[2] = l2;
  e.xclient.data.l[3] = l3;
  e.xclient.data.l[4] = l4;
  XSendEvent(dpy, target, False, NoEventMask, &e);
  XFlush(dpy);
}

/* Waits up to `seconds` for the next event; returns 0 on timeout. */
static int next_event(XEvent* e, double seconds) {
  const int fd = ConnectionNumber(dpy);
  struct timespec start, now;
  clock_gettime(CLOCK_MONOTONIC, &start);
  for (;;) {
    if (XPending(dpy) > 0) {
      XNextEvent(dpy, e);
      return 1;
    }
    clock_gettime(CLOCK_MONOTONIC, &now);
    const double left = seconds - ((double)(now.tv_sec - start.tv_sec) + 1e-9 * (double)(now.tv_nsec - start.tv_nsec));
    if (left <= 0) return 0;
    fd_set set;
    FD_ZERO(&set);
    FD_SET(fd, &set);
    struct timeval tv = {(time_t)left, (suseconds_t)((left - (double)(time_t)left) * 1e6)};
    select(fd + 1, &set, NULL, NULL, &tv);
  }
}

int main(int argc, char** argv) {
  if (argc != 5) {
    fprintf(stderr, "usage: xdnd_drop WINDOW_ID X Y FILE\n");
    return 2;
  }
  dpy = XOpenDisplay(NULL);
  if (!dpy) {
    fprintf(stderr, "xdnd_drop: cannot open the display\n");
    return 1;
  }
  const Window target = (Window)strtoul(argv[1], NULL, 0);
  const int x = atoi(argv[2]), y = atoi(argv[3]);
  char uri[4096];
  snprintf(uri, sizeof uri, "file://%s\r\n", argv[4]);

  a_aware = XInternAtom(dpy, "XdndAware", False);
  a_enter = XInternAtom(dpy, "XdndEnter", False);
  a_position = XInternAtom(dpy, "XdndPosition", False);
  a_status = XInternAtom(dpy, "XdndStatus", False);
  a_drop = XInternAtom(dpy, "XdndDrop", False);
  a_finished = XInternAtom(dpy, "XdndFinished", False);
  a_selection = XInternAtom(dpy, "XdndSelection", False);
  a_copy = XInternAtom(dpy, "XdndActionCopy", False);
  a_uri_list = XInternAtom(dpy, "text/uri-list", False);

  /* The target must announce XDND support, with its protocol version. */
  Atom type;
  int format;
  unsigned long n, after;
  unsigned char* data = NULL;
  if (XGetWindowProperty(dpy, target, a_aware, 0, 1, False, AnyPropertyType, &type, &format, &n, &after, &data) !=
          Success ||
      n == 0) {
    fprintf(stderr, "xdnd_drop: window 0x%lx is not XdndAware\n", (unsigned long)target);
    return 1;
  }
  long version = *(Atom*)data;
  XFree(data);
  if (version > 5) version = 5;

  const Window source = XCreateSimpleWindow(dpy, DefaultRootWindow(dpy), 0, 0, 1, 1, 0, 0, 0);
  XSelectInput(dpy, source, PropertyChangeMask);
  XSetSelectionOwner(dpy, a_selection, source, CurrentTime);
  send_message(target, source, a_enter, version << 24, (long)a_uri_list, None, None);
  send_message(target, source, a_position, 0, ((long)x << 16) | (y & 0xffff), CurrentTime, (long)a_copy);

  int accepted = -1, finished = 0, served = 0;
  XEvent e;
  while (!finished && next_event(&e, 10.0)) {
    if (e.type == ClientMessage && e.xclient.message_type == a_status) {
      if (accepted < 0) {
        accepted = (int)(e.xclient.data.l[1] & 1);
        if (!accepted) {
          fprintf(stderr, "xdnd_drop: the target refused the drop (XdndStatus without accept)\n");
          return 1;
        }
        send_message(target, source, a_drop, 0, CurrentTime, 0, 0);
      }
    } else if (e.type == SelectionRequest) {
      /* The target asks for the data: the file's URI in the property it names. */
      XSelectionRequestEvent* r = &e.xselectionrequest;
      XEvent reply;
      memset(&reply, 0, sizeof reply);
      reply.xselection.type = SelectionNotify;
      reply.xselection.display = dpy;
      reply.xselection.requestor = r->requestor;
      reply.xselection.selection = r->selection;
      reply.xselection.target = r->target;
      reply.xselection.time = r->time;
      reply.xselection.property = None;
      if (r->target == a_uri_list) {
        const Atom property = r->property != None ? r->property : r->target;
        XChangeProperty(dpy, r->requestor, property, a_uri_list, 8, PropModeReplace, (unsigned char*)uri,
                        (int)strlen(uri));
        reply.xselection.property = property;
        served = 1;
      }
      XSendEvent(dpy, r->requestor, False, NoEventMask, &reply);
      XFlush(dpy);
    } else if (e.type == ClientMessage && e.xclient.message_type == a_finished) {
      finished = 1;
    }
  }
  if (accepted != 1) {
    fprintf(stderr, "xdnd_drop: no XdndStatus from the target\n");
    return 1;
  }
  if (!served) {
    fprintf(stderr, "xdnd_drop: the target never asked for the data\n");
    return 1;
  }
  if (!finished && version >= 2) {
    fprintf(stderr, "xdnd_drop: no XdndFinished from the target\n");
    return 1;
  }
  printf("xdnd_drop: dropped %s (XDND version %ld)\n", argv[4], version);
  XCloseDisplay(dpy);
  return 0;
}
