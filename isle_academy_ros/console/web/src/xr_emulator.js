// Test-only: installs iwer's emulated Quest headset into a page without WebXR (injected
// by the browser tests before the page's scripts run; never served to a person).
import { XRDevice, metaQuest3 } from 'iwer';

const device = new XRDevice(metaQuest3);
// Headless Chromium has a native navigator.xr without a device: replace it.
device.installRuntime({ forceInstall: true });
window.__iwerDevice = device;
